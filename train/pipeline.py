"""One model through the four stages: encoder → latents → regressor → evaluation.

Each stage's output lives in ``<out>/<model>/`` with the key of its inputs; a re-run skips
every stage whose key still matches, so interrupted runs resume and finished ones are free.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from train import artifact, cache
from train.atomic import torch_save, write_json
from train.data import Collection, Split, holdout
from train.errors import TrainError
from train.evaluate import baseline, model_figures
from train.fit import EpochHook, History, fit, is_main_process, wait_for_everyone
from train.models import Encoder, FrozenBackbone, create
from train.regress import Proprioceptor, train_regressor

ENCODER = "encoder.pt"
LATENTS = "latents.h5"
REGRESSOR = "regressor.pt"
METRICS = "metrics.json"
PREDICTIONS = "predictions.npz"
RUN = "run.json"
BATCH = 32  # frames per encoder forward pass when computing latents


@dataclass
class Settings:
    data: Path
    camera: str
    out: Path
    device: str = "cpu"
    epochs: int | None = None  # encoder training; None: each model's own default
    seed: int = 0
    pretrained: bool = True
    weights_dir: Path | None = None


class Reporter:
    """What the pipeline tells its caller; the CLI turns it into rich progress bars."""

    def stage(self, model: str, stage: str, total: int | None = None) -> None: ...
    def advance(self, n: int = 1) -> None: ...
    def done(self, model: str, stage: str, note: str = "") -> None: ...


class _Objective(nn.Module):
    """A model whose ``loss`` is its forward pass (what DDP needs to synchronise gradients)."""

    def __init__(self, model: nn.Module) -> None:
        super().__init__()
        self.model = model

    def forward(self, *batch: torch.Tensor) -> torch.Tensor:
        return self.model.loss(*batch)


def file_key(path: Path) -> str:
    with path.open("rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()[:16]


def claim_run_folder(settings: Settings, collection: Collection) -> dict:
    """Create ``<out>/run.json`` or check that the folder belongs to this dataset and camera."""
    content = {s: split.content_key for s, split in collection.splits.items()}
    run = {"data": str(settings.data.resolve()), "camera": settings.camera, "content": content}
    path = settings.out / RUN
    if path.is_file():
        old = json.loads(path.read_text())
        if old.get("content") != content or old.get("camera") != settings.camera:
            raise TrainError(
                f"{settings.out} holds a run on {old.get('data')} (camera {old.get('camera')}), not on "
                f"{settings.data} (camera {settings.camera}) as it is now; give another --out"
            )
        return old
    settings.out.mkdir(parents=True, exist_ok=True)
    write_json(path, run)
    return run


class ModelRun:
    def __init__(self, name: str, settings: Settings, collection: Collection, reporter: Reporter) -> None:
        self.name, self.s, self.data, self.r = name, settings, collection, reporter
        self.folder = settings.out / name
        self.folder.mkdir(parents=True, exist_ok=True)
        self.timing: dict[str, float] = {}

    # -- stage 1 -----------------------------------------------------------------------------
    def encoder(self) -> Encoder:
        # Built without weights first: a cached checkpoint holds the backbone too, so a finished
        # stage needs no weights file on this machine.
        encoder = create(self.name, pretrained=False)
        split = {"vae": "unsupervised", "surrogate": "finetune", "none": None}[encoder.stage]
        config = {
            "model": self.name,
            "pretrained": self.s.pretrained,
            "epochs": self.s.epochs or encoder.recipe.epochs,
            "seed": self.s.seed,
            "camera": self.s.camera,
            "trained_on": split,
            "data": self.data[split].content_key if split else None,
        }
        path = self.folder / ENCODER
        if path.is_file():
            saved = torch.load(path, map_location="cpu", weights_only=True)
            if saved.get("config") == config:
                artifact.load_encoder_state(encoder, saved["state"])
                self.r.done(self.name, "encoder", "cached")
                return encoder
        if self.s.pretrained:
            encoder = create(self.name, pretrained=True, weights_dir=self.s.weights_dir)
        t0 = time.perf_counter()
        history: dict = {}
        if encoder.stage == "vae":
            history = self._train_vae(encoder, self.data["unsupervised"], config["epochs"])
        elif encoder.stage == "surrogate":
            assert isinstance(encoder, FrozenBackbone)
            history = self._train_surrogate(encoder, self.data["finetune"], config["epochs"])
        if is_main_process():  # under `accelerate launch` every process trained; one writes
            torch_save(path, {"config": config, "state": encoder.encoder_state(), "history": history})
        wait_for_everyone(self.s.device)
        self.timing["encoder_s"] = time.perf_counter() - t0
        self.r.done(self.name, "encoder", "trained" if encoder.stage != "none" else "no training needed")
        return encoder

    def _frames(self, split: Split, encoder: Encoder) -> np.ndarray:
        self.r.stage(self.name, f"decode {split.name}", len(split))
        return split.frames(self.s.camera, encoder.spec, progress=self.r.advance)

    def _epoch_hook(self) -> EpochHook:
        return lambda epoch, train, val: self.r.advance()

    def _fit(
        self,
        module: nn.Module,
        params: list[nn.Parameter],
        loss: Callable[..., torch.Tensor],
        train: tuple[torch.Tensor, ...],
        val: tuple[torch.Tensor, ...],
        encoder: Encoder,
        epochs: int,
    ) -> History:
        """``fit`` with the encoder's own recipe (learning rate, batch, patience)."""
        rec = encoder.recipe
        return fit(
            module,
            params,
            loss,
            train,
            val,
            lr=rec.lr,
            batch_size=rec.batch_size,
            weight_decay=rec.weight_decay,
            max_epochs=epochs,
            patience=rec.patience,
            device=self.s.device,
            seed=self.s.seed,
            on_epoch=self._epoch_hook(),
        )

    def _train_vae(self, vae: Encoder, split: Split, epochs: int) -> dict:
        x = vae.spec.to_tensor(self._frames(split, vae))
        val = torch.from_numpy(holdout(split.episodes, seed=self.s.seed))
        self.r.stage(self.name, "train VAE (unsupervised)", epochs)
        # the loss through forward(), so that DDP synchronises it
        hist = self._fit(
            _Objective(vae), list(vae.parameters()), lambda m, xb: m(xb), (x[~val],), (x[val],), vae, epochs
        )
        vae.to("cpu")
        return hist.to_dict()

    def _train_surrogate(self, enc: FrozenBackbone, split: Split, epochs: int) -> dict:
        # The backbone is frozen and deterministic (eval mode, no augmentation), so its
        # features are computed once and only the reductor and surrogate see every epoch.
        frames = self._frames(split, enc)
        self.r.stage(self.name, "backbone features (finetune)", len(frames))
        enc.to(self.s.device).eval()
        feats = []
        with torch.no_grad():
            for i in range(0, len(frames), BATCH):
                x = enc.spec.to_tensor(frames[i : i + BATCH]).to(self.s.device)
                feats.append(enc.features(x).float().cpu())
                self.r.advance(len(x))
        f = torch.cat(feats)
        y = torch.from_numpy(split.states)
        val = torch.from_numpy(holdout(split.episodes, seed=self.s.seed))
        heads = enc.head()

        def loss(m: nn.Module, fb: torch.Tensor, yb: torch.Tensor) -> torch.Tensor:
            return nn.functional.mse_loss(m(fb), yb)

        self.r.stage(self.name, "train reductor via surrogate (finetune)", epochs)
        hist = self._fit(
            heads, list(heads.parameters()), loss, (f[~val], y[~val]), (f[val], y[val]), enc, epochs
        )
        enc.to("cpu")
        return hist.to_dict()

    # -- stage 2 -----------------------------------------------------------------------------
    def latents(self, encoder: Encoder) -> cache.Latents:
        enc_key = file_key(self.folder / ENCODER)
        key = ":".join(
            [enc_key, self.s.camera, self.data["proprio"].content_key, self.data["test"].content_key]
        )
        path = self.folder / LATENTS
        cached = cache.load(path, key)
        if cached is not None:
            self.r.done(self.name, "latents", "cached")
            return cached
        t0 = time.perf_counter()
        device = self.s.device if encoder.stage != "none" else "cpu"  # OpenCV detects on the CPU
        encoder.to(device).eval()
        out: cache.Latents = {}
        for name in ("proprio", "test"):
            split = self.data[name]
            self.r.stage(self.name, f"latents ({name})", len(split))
            zs = []
            for chunk in split.iter_frames(self.s.camera):
                prepared = np.stack([encoder.spec.prepare(f) for f in chunk])
                for i in range(0, len(prepared), BATCH):
                    zs.append(encoder.encode_batch(prepared[i : i + BATCH], device))
                self.r.advance(len(chunk))
            out[name] = {
                "z": np.concatenate(zs).astype(np.float32),
                "y": split.states,
                "episode": split.episodes,
            }
        encoder.to("cpu")
        cache.save(path, key, out)
        self.timing["latents_s"] = time.perf_counter() - t0
        self.r.done(self.name, "latents", "computed")
        return out

    # -- stages 3 and 4 ----------------------------------------------------------------------
    def regressor(self, latents: cache.Latents) -> tuple[Proprioceptor, np.ndarray, dict]:
        key = f"{file_key(self.folder / LATENTS)}:{self.s.seed}"
        path = self.folder / REGRESSOR
        p = latents["proprio"]
        if path.is_file():
            saved = torch.load(path, map_location="cpu", weights_only=True)
            if saved.get("key") == key:
                model = Proprioceptor(p["z"].shape[1])
                model.load_state_dict(saved["state"])
                self.r.done(self.name, "regressor", "cached")
                return model, saved["train_mask"].numpy(), saved["history"]
        t0 = time.perf_counter()
        self.r.stage(self.name, "regressor (proprio)", None)
        res = train_regressor(p["z"], p["y"], p["episode"], seed=self.s.seed, on_epoch=self._epoch_hook())
        hist = res.history.to_dict()
        mask = torch.from_numpy(res.train_mask)
        torch_save(path, {"key": key, "state": res.model.state_dict(), "train_mask": mask, "history": hist})
        self.timing["regressor_s"] = time.perf_counter() - t0
        self.r.done(self.name, "regressor", f"{hist['epochs_run']} epochs, best {hist['best_epoch'] + 1}")
        return res.model, res.train_mask, hist

    def evaluate(
        self,
        encoder: Encoder,
        model: Proprioceptor,
        train_mask: np.ndarray,
        hist: dict,
        latents: cache.Latents,
    ) -> dict:
        t, p = latents["test"], latents["proprio"]
        pred = model.predict(t["z"])
        metrics = {
            "model": self.name,
            "family": encoder.family,
            "camera": self.s.camera,
            "figures": model_figures(pred, t["y"], t["episode"]),
            "baseline": baseline(p["y"][train_mask], t["y"]),
            "regressor": {k: hist[k] for k in ("epochs_run", "best_epoch", "stopped_early")},
            "frames": {
                "proprio_train": int(train_mask.sum()),
                "proprio_val": int((~train_mask).sum()),
                "test": len(t["y"]),
            },
            "timing": self.timing,
        }
        np.savez(self.folder / PREDICTIONS, pred=pred, truth=t["y"], episode=t["episode"])
        artifact.save(
            self.folder / artifact.FILENAME,
            encoder=encoder,
            regressor=model,
            camera=self.s.camera,
            data=str(self.s.data),
            box=self.data.workspace(),
        )
        write_json(self.folder / METRICS, metrics)
        return metrics

    def run(self) -> dict:
        encoder = self.encoder()
        latents = self.latents(encoder)
        model, mask, hist = self.regressor(latents)
        return self.evaluate(encoder, model, mask, hist, latents)


def train_models(
    names: list[str],
    settings: Settings,
    reporter: Reporter,
    on_model: Callable[[dict], None] | None = None,
    collection: Collection | None = None,
) -> list[dict]:
    collection = collection or Collection.open(settings.data, settings.camera)
    if is_main_process():
        claim_run_folder(settings, collection)
    wait_for_everyone(settings.device)
    results = []
    for name in names:
        model_run = ModelRun(name, settings, collection, reporter)
        if not is_main_process():
            model_run.encoder()  # the only stage that trains across processes
            continue
        metrics = model_run.run()
        results.append(metrics)
        if on_model:
            on_model(metrics)
    return results
