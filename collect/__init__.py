"""Collection: cameras, the synchronised recorder, LeRobot writing and the four-way split."""

SPLITS: tuple[str, ...] = ("unsupervised", "finetune", "proprio", "test")
