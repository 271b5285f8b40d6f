"""Errors of the training side; each message is one line a user can act on."""

from __future__ import annotations

from al5d.errors import AL5DError


class TrainError(AL5DError):
    """A training input or run folder is not what the command needs."""


class WeightsMissing(TrainError):
    """A pretrained weights file is not on this machine (nothing is ever downloaded)."""
