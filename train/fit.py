"""Training loops with early stopping on a validation loss.

Encoder loops go through Hugging Face Accelerate, so ``accelerate launch al5d-train ...``
spreads them over several GPUs or machines without code changes; in one plain process
the Accelerator is just the device.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import torch
from torch import nn
from torch.utils.data import DataLoader, TensorDataset

from train.errors import TrainError

if TYPE_CHECKING:
    from accelerate import Accelerator

EpochHook = Callable[[int, float, float], None]  # epoch, train loss, validation loss


@dataclass
class History:
    train: list[float] = field(default_factory=list)
    val: list[float] = field(default_factory=list)
    best_epoch: int = -1
    stopped_early: bool = False

    @property
    def best_val(self) -> float:
        return self.val[self.best_epoch] if self.best_epoch >= 0 else math.inf

    def to_dict(self) -> dict:
        return {
            "train_loss": self.train,
            "val_loss": self.val,
            "best_epoch": self.best_epoch,
            "epochs_run": len(self.train),
            "stopped_early": self.stopped_early,
        }


def pick_device(name: str) -> str:
    """``auto`` → cuda when present, else cpu; ``cuda`` without a GPU is an error."""
    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and not torch.cuda.is_available():
        raise TrainError("--device cuda: no CUDA GPU is visible to torch here; use --device auto or cpu")
    if name not in ("cpu", "cuda"):
        raise TrainError(f"--device {name!r}: choose auto, cpu or cuda")
    return name


_ACCELERATORS: dict[str, Accelerator] = {}


def distributed() -> bool:
    """True inside ``accelerate launch`` (or torchrun) with more than one process."""
    return int(os.environ.get("WORLD_SIZE", "1")) > 1


def is_main_process() -> bool:
    return int(os.environ.get("RANK", "0")) == 0


def wait_for_everyone(device: str) -> None:
    if distributed():
        accelerator(device).wait_for_everyone()


def accelerator(device: str) -> Accelerator:
    """One Accelerator per process and device (Accelerate's state is process-wide)."""
    from accelerate import Accelerator

    if device not in _ACCELERATORS:
        _ACCELERATORS[device] = Accelerator(cpu=device == "cpu")
    return _ACCELERATORS[device]


def _loader(tensors: tuple[torch.Tensor, ...], batch_size: int, shuffle: bool, seed: int) -> DataLoader:
    n = len(tensors[0])
    # BatchNorm1d cannot train on a batch of one; drop such a trailing batch only.
    drop_last = shuffle and n > batch_size and n % batch_size == 1
    gen = torch.Generator().manual_seed(seed)
    return DataLoader(
        TensorDataset(*tensors), batch_size=batch_size, shuffle=shuffle, drop_last=drop_last, generator=gen
    )


def fit(
    module: nn.Module,
    params: list[nn.Parameter],
    loss_fn: Callable[..., torch.Tensor],
    train: tuple[torch.Tensor, ...],
    val: tuple[torch.Tensor, ...],
    *,
    lr: float,
    batch_size: int,
    weight_decay: float = 0.0,
    max_epochs: int,
    patience: int,
    device: str,
    seed: int = 0,
    on_epoch: EpochHook | None = None,
    use_accelerate: bool = True,
) -> History:
    """Adam on ``loss_fn(module, *batch)``; keep the weights of the best validation epoch.

    Stops after ``patience`` epochs without improvement or at ``max_epochs``; the best weights
    (a deep copy, not the last epoch's) are loaded back into ``module`` at the end.
    """
    torch.manual_seed(seed)
    opt = torch.optim.Adam(params, lr=lr, weight_decay=weight_decay)
    train_dl = _loader(train, batch_size, True, seed)
    val_dl = _loader(val, max(batch_size, 256), False, seed)
    if use_accelerate:  # Accelerate places the batches and gathers the losses across processes
        acc = accelerator(device)
        module, opt, train_dl, val_dl = acc.prepare(module, opt, train_dl, val_dl)
        backward, gather, move = acc.backward, acc.gather_for_metrics, list
    else:
        module.to(device)

        def move(batch: list[torch.Tensor]) -> list[torch.Tensor]:
            return [b.to(device) for b in batch]

        backward, gather = (lambda loss: loss.backward()), (lambda t: t)
    history = History()
    best_state = None
    stale = 0
    for epoch in range(max_epochs):
        module.train()
        total, count = 0.0, 0
        for raw in train_dl:
            batch = move(raw)
            loss = loss_fn(module, *batch)
            opt.zero_grad(set_to_none=True)
            backward(loss)
            opt.step()
            total += float(loss.detach()) * len(batch[0])
            count += len(batch[0])
        history.train.append(total / max(count, 1))
        history.val.append(_evaluate(module, loss_fn, val_dl, move, gather))
        if on_epoch:
            on_epoch(epoch, history.train[-1], history.val[-1])
        if history.val[-1] < history.best_val or history.best_epoch < 0:
            history.best_epoch = epoch
            best_state = copy.deepcopy(_unwrap(module).state_dict())
            stale = 0
        else:
            stale += 1
            if stale >= patience:
                history.stopped_early = True
                break
    if best_state is not None:
        _unwrap(module).load_state_dict(best_state)
    return history


@torch.no_grad()
def _evaluate(
    module: nn.Module,
    loss_fn: Callable[..., torch.Tensor],
    loader: DataLoader,
    move: Callable[[list[torch.Tensor]], list[torch.Tensor]],
    gather: Callable[[torch.Tensor], torch.Tensor],
) -> float:
    module.eval()
    losses, sizes = [], []
    for raw in loader:
        batch = move(raw)
        losses.append(gather(loss_fn(module, *batch).reshape(1)).mean().item())
        sizes.append(len(batch[0]))
    if not losses:
        return math.nan
    return float(np.average(losses, weights=sizes))


def _unwrap(module: nn.Module) -> nn.Module:
    return getattr(module, "module", module)
