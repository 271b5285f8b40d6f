"""The model registry: every model builds, trains a step, saves and reloads; weights on disk."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from train import weights
from train.artifact import load_encoder_state
from train.errors import TrainError, WeightsMissing
from train.models import PAPER, FrozenBackbone, create, names, resolve
from train.models.base import IMAGENET_MEAN, IMAGENET_STD


def _frames(model, n: int = 2, seed: int = 0) -> np.ndarray:
    size = model.spec.size or 96
    return np.random.default_rng(seed).integers(0, 256, (n, size, size, 3), dtype=np.uint8)


def test_registry_names_and_selections():
    assert names()[:9] == list(PAPER)
    assert "effnet-lite0-128" in names()
    assert resolve("paper") == list(PAPER)
    assert resolve("all") == names()
    assert resolve("aruco-128, conv-vae-128,aruco-128") == ["aruco-128", "conv-vae-128"]
    with pytest.raises(TrainError, match=r"unknown model 'resnet-50'.*conv-vae-128"):
        resolve("resnet-50")


@pytest.mark.parametrize("name", names())
def test_model_builds_trains_a_step_saves_and_reloads(name: str, tmp_path):
    torch.manual_seed(0)
    model = create(name, pretrained=False)
    frames = _frames(model)
    y = torch.rand(len(frames), 6)
    if model.stage == "vae":
        before = [p.detach().clone() for p in model.parameters()]
        opt = torch.optim.Adam(model.parameters(), lr=1e-3)
        model.train()
        loss = model.loss(model.spec.to_tensor(frames))
    elif model.stage == "surrogate":
        assert isinstance(model, FrozenBackbone)
        head = model.head()
        before = [p.detach().clone() for p in head.parameters()]
        opt = torch.optim.Adam(head.parameters(), lr=1e-3)
        model.train()
        assert not model.backbone.training  # frozen BatchNorm statistics never move
        loss = torch.nn.functional.mse_loss(head(model.features(model.spec.to_tensor(frames))), y)
        assert all(not p.requires_grad for p in model.backbone.parameters())
    else:
        before, opt, loss = [], None, None
    if opt is not None:
        assert torch.isfinite(loss)
        loss.backward()
        opt.step()
        after = list(model.parameters()) if model.stage == "vae" else list(model.head().parameters())
        assert any(not torch.equal(a, b) for a, b in zip(before, after, strict=True))
    z = model.encode_batch(frames)
    assert z.shape == (len(frames), model.latent_dim) == (2, int(name.rsplit("-", 1)[1]))
    path = tmp_path / "encoder.pt"
    torch.save(model.encoder_state(), path)
    assert not any(k.startswith("surrogate.") for k in model.encoder_state())
    again = create(name, pretrained=False)
    load_encoder_state(again, torch.load(path, weights_only=True))
    np.testing.assert_allclose(again.encode_batch(frames), z, rtol=1e-5, atol=1e-5)


def test_input_specs_follow_the_paper():
    sizes = {n: create(n, pretrained=False).spec for n in names()}
    assert sizes["conv-vae-128"].size == 64 and sizes["conv-vae-128"].mean is None
    for n in ("vgg19-128", "vgg19-256", "resnet50-128", "resnet50-256"):
        assert sizes[n].size == 256 and sizes[n].mean == IMAGENET_MEAN and sizes[n].std == IMAGENET_STD
    for n in ("vit-base-128", "vit-large-128", "effnet-lite0-128"):
        assert sizes[n].size == 224 and sizes[n].mean == IMAGENET_MEAN
    assert sizes["aruco-128"].size is None


def test_prepare_resizes_the_shorter_side_and_crops_the_centre():
    spec = create("conv-vae-128", pretrained=False).spec
    frame = np.zeros((120, 160, 3), np.uint8)
    frame[:, 20:140] = 255  # the centre square of a 4:3 frame
    out = spec.prepare(frame)
    assert out.shape == (64, 64, 3)
    assert out[:, 1:-1].min() == 255  # the black side bands were cropped away (edges blend)
    with pytest.raises(ValueError, match="HxWx3 uint8"):
        spec.prepare(np.zeros((8, 8), np.uint8))


def test_imagenet_normalisation_is_applied():
    spec = create("resnet50-128", pretrained=False).spec
    x = spec.to_tensor(np.full((1, 4, 4, 3), 255, np.uint8))
    expected = [(1 - m) / s for m, s in zip(IMAGENET_MEAN, IMAGENET_STD, strict=True)]
    np.testing.assert_allclose(x[0, :, 0, 0].numpy(), expected, rtol=1e-6)


def test_resnet50_loads_imagenet_weights_from_the_torch_hub_cache(tmp_path, monkeypatch):
    import torchvision

    monkeypatch.setenv("TORCH_HOME", str(tmp_path))
    ckpt = tmp_path / "hub" / "checkpoints"
    ckpt.mkdir(parents=True)
    torch.manual_seed(123)
    reference = torchvision.models.resnet50(weights=None).state_dict()
    torch.save(reference, ckpt / "resnet50-0676ba61.pth")  # torchvision's own file name
    model = create("resnet50-128", pretrained=True)
    conv1 = model.backbone[0].weight
    assert torch.equal(conv1, reference["conv1.weight"])
    # --weights-dir comes first
    other = tmp_path / "elsewhere"
    other.mkdir()
    torch.manual_seed(7)
    torch.save(torchvision.models.resnet50(weights=None).state_dict(), other / "resnet50-0676ba61.pth")
    model2 = create("resnet50-256", pretrained=True, weights_dir=other)
    assert not torch.equal(model2.backbone[0].weight, reference["conv1.weight"])


def test_missing_weights_name_the_file_and_where_it_belongs(tmp_path, monkeypatch):
    monkeypatch.setenv("TORCH_HOME", str(tmp_path))
    for name, file in [
        ("vgg19-128", "vgg19-dcbb9e9d.pth"),
        ("vit-large-128", "vit_l_16-852ce7e3.pth"),
        ("vit-base-128", "vit_b_16-c867db91.pth"),
        ("resnet50-128", "resnet50-0676ba61.pth"),
    ]:
        with pytest.raises(WeightsMissing) as e:
            create(name, pretrained=True)
        msg = str(e.value)
        assert file in msg and str(tmp_path / "hub" / "checkpoints") in msg
        assert f"https://download.pytorch.org/models/{file}" in msg and "\n" not in msg


def test_a_corrupt_weights_file_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("TORCH_HOME", str(tmp_path))
    (tmp_path / "hub" / "checkpoints").mkdir(parents=True)
    (tmp_path / "hub" / "checkpoints" / "resnet50-0676ba61.pth").write_bytes(b"<html>not weights</html>")
    with pytest.raises(WeightsMissing, match="not a readable weights file"):
        create("resnet50-128", pretrained=True)


def test_effnet_lite0_weights_come_from_the_wheel():
    path = weights.effnet_lite0_file()
    assert path.name == "efficientnet-lite0-57934424.pth" and path.is_file()
    state = torch.load(path, weights_only=True)
    model = create("effnet-lite0-128", pretrained=True)
    assert torch.equal(model.backbone.net._conv_stem.weight, state["_conv_stem.weight"])
    # ImageNet features are informative: two different images give different features
    f = model.features(model.spec.to_tensor(_frames(model)))
    assert f.shape == (2, 1280) and not torch.allclose(f[0], f[1])


def test_vit_projection_follows_the_paper_and_runs_one_backbone_pass(monkeypatch):
    model = create("vit-base-128", pretrained=False)
    linears = [m for m in model.reductor if isinstance(m, torch.nn.Linear)]
    assert [(m.in_features, m.out_features) for m in linears] == [(768, 384), (384, 192), (192, 128)]
    calls = []
    model.backbone.vit.encoder.register_forward_hook(lambda *a: calls.append(1))
    model.eval()
    model.encode_batch(_frames(model, n=1))  # BatchNorm1d in eval mode takes a batch of one
    assert calls == [1]
