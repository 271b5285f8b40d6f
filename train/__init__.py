"""Training: the paper's latent-representation models, their pipeline, evaluation and reports."""

from al5d.config_space import COMPONENTS

JOINTS: tuple[str, ...] = tuple(COMPONENTS)
