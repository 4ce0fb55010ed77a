"""A one-hidden-layer network trained by backpropagation, in numpy (the paper's recogniser).

tanh hidden layer, softmax output, cross-entropy loss, mini-batch Adam with L2 weight decay.
Inputs are standardised with the training set's mean and spread, which are stored with the
weights. Given the seed, training is deterministic (one process, one BLAS configuration).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from vgp.vision import VisionError

Array = NDArray[np.float64]
MODEL_FORMAT = 1


@dataclass
class MLP:
    """Weights, input normalisation and class names of a trained network."""

    w1: Array  # (D, H)
    b1: Array  # (H,)
    w2: Array  # (H, C)
    b2: Array  # (C,)
    mean: Array  # (D,)
    scale: Array  # (D,) 1 / spread
    classes: tuple[str, ...]
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def n_inputs(self) -> int:
        return int(self.w1.shape[0])

    def _check(self, x: NDArray[np.floating]) -> None:
        if x.ndim != 2 or x.shape[1] != self.n_inputs:
            raise VisionError(f"network takes (N, {self.n_inputs}) features, got {x.shape}")

    def proba(self, x: NDArray[np.floating]) -> Array:
        """Softmax class probabilities of ``(N, D)`` raw features."""
        self._check(x)
        z = (np.asarray(x, np.float64) - self.mean) * self.scale
        return _softmax(np.tanh(z @ self.w1 + self.b1) @ self.w2 + self.b2)

    def predict(self, x: NDArray[np.floating]) -> tuple[NDArray[np.int64], Array]:
        """Most probable class index and its probability (the confidence)."""
        p = self.proba(x)
        k = p.argmax(axis=1)
        return k, p[np.arange(len(k)), k]


def _softmax(logits: Array) -> Array:
    e = np.exp(logits - logits.max(axis=1, keepdims=True))
    return np.asarray(e / e.sum(axis=1, keepdims=True), np.float64)


def init_mlp(x: NDArray[np.floating], classes: Sequence[str], hidden: int,
             rng: np.random.Generator) -> MLP:
    """Glorot-initialised network whose input normalisation is fitted to ``x``."""
    xd = np.asarray(x, np.float64)
    d, c = xd.shape[1], len(classes)
    mean = xd.mean(axis=0)
    std = xd.std(axis=0)
    scale = np.where(std > 1e-6, 1.0 / np.maximum(std, 1e-6), 0.0)
    lim1 = np.sqrt(6.0 / (d + hidden))
    lim2 = np.sqrt(6.0 / (hidden + c))
    return MLP(
        w1=rng.uniform(-lim1, lim1, (d, hidden)), b1=np.zeros(hidden),
        w2=rng.uniform(-lim2, lim2, (hidden, c)), b2=np.zeros(c),
        mean=mean, scale=scale, classes=tuple(classes),
    )


@dataclass(frozen=True)
class FitConfig:
    """Optimiser settings; the defaults train the letter network in a few seconds."""

    epochs: int = 60
    batch: int = 128
    lr: float = 3e-3
    lr_final: float = 1e-4  # cosine decay to this
    weight_decay: float = 1e-4
    beta1: float = 0.9
    beta2: float = 0.999


def loss_and_grads(net: MLP, z: Array, onehot: Array, weight_decay: float
                   ) -> tuple[float, tuple[Array, Array, Array, Array]]:
    """Mean cross-entropy of standardised inputs ``z`` and its gradients (backpropagation).

    The L2 term ``weight_decay / 2 * |W|^2`` enters the gradients (not the returned loss).
    Returns the gradients of (w1, b1, w2, b2).
    """
    n = len(z)
    h = np.tanh(z @ net.w1 + net.b1)
    p = _softmax(h @ net.w2 + net.b2)
    loss = float(-np.log(np.maximum((p * onehot).sum(axis=1), 1e-12)).mean())
    g_out = (p - onehot) / n  # d loss / d logits
    g_w2 = h.T @ g_out + weight_decay * net.w2
    g_b2 = g_out.sum(axis=0)
    g_h = (g_out @ net.w2.T) * (1 - h * h)
    g_w1 = z.T @ g_h + weight_decay * net.w1
    g_b1 = g_h.sum(axis=0)
    return loss, (g_w1, g_b1, g_w2, g_b2)


def fit(net: MLP, x: NDArray[np.floating], y: NDArray[np.int64], rng: np.random.Generator,
        cfg: FitConfig | None = None, on_epoch: Callable[[int, float], None] | None = None
        ) -> list[float]:
    """Train ``net`` in place by backpropagation; returns the mean loss of each epoch
    (``on_epoch`` is told each epoch's number and loss: progress only)."""
    cfg = cfg or FitConfig()
    net._check(x)
    if len(x) != len(y) or len(x) == 0:
        raise VisionError(f"need as many labels as samples, got {len(x)} and {len(y)}")
    z = (np.asarray(x, np.float64) - net.mean) * net.scale
    n, c = len(z), len(net.classes)
    onehot = np.eye(c)[y]
    params = [net.w1, net.b1, net.w2, net.b2]
    m = [np.zeros_like(p) for p in params]
    v = [np.zeros_like(p) for p in params]
    steps_per_epoch = (n + cfg.batch - 1) // cfg.batch
    total = cfg.epochs * steps_per_epoch
    t = 0
    losses: list[float] = []
    for _ in range(cfg.epochs):
        order = rng.permutation(n)
        acc = 0.0
        for i in range(0, n, cfg.batch):
            idx = order[i : i + cfg.batch]
            loss, grads = loss_and_grads(net, z[idx], onehot[idx], cfg.weight_decay)
            acc += loss * len(idx)
            t += 1
            lr = cfg.lr_final + 0.5 * (cfg.lr - cfg.lr_final) * (1 + np.cos(np.pi * t / total))
            for k, (prm, grad) in enumerate(zip(params, grads, strict=True)):
                m[k] = cfg.beta1 * m[k] + (1 - cfg.beta1) * grad
                v[k] = cfg.beta2 * v[k] + (1 - cfg.beta2) * grad * grad
                mh = m[k] / (1 - cfg.beta1**t)
                vh = v[k] / (1 - cfg.beta2**t)
                prm -= lr * mh / (np.sqrt(vh) + 1e-8)
        losses.append(acc / n)
        if on_epoch is not None:
            on_epoch(len(losses), losses[-1])
    return losses


def save_mlp(net: MLP, path: Path) -> None:
    """Write weights, normalisation, classes and metadata to a compressed ``.npz``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {"format": MODEL_FORMAT, **net.meta}
    with path.open("wb") as fh:
        np.savez_compressed(
            fh,
            w1=net.w1.astype(np.float32), b1=net.b1.astype(np.float32),
            w2=net.w2.astype(np.float32), b2=net.b2.astype(np.float32),
            mean=net.mean.astype(np.float32), scale=net.scale.astype(np.float32),
            classes=np.array(net.classes, dtype=np.str_),
            meta=np.array(json.dumps(meta, sort_keys=True)),
        )


def load_mlp(path: Path) -> MLP:
    """Read a network written by ``save_mlp``; a clear error if the file is not one."""
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: np.asarray(data[k]) for k in data.files}
    except (OSError, ValueError, EOFError) as exc:
        raise VisionError(f"{path}: cannot read letter model ({exc}); run `vgp vision train`") \
            from exc
    need = {"w1", "b1", "w2", "b2", "mean", "scale", "classes", "meta"}
    if missing := need - arrays.keys():
        raise VisionError(f"{path}: not a letter model, missing {sorted(missing)}")
    meta = json.loads(str(arrays["meta"]))
    if meta.get("format") != MODEL_FORMAT:
        raise VisionError(f"{path}: model format {meta.get('format')}, expected {MODEL_FORMAT}; "
                          "retrain with `vgp vision train`")
    f64 = {k: arrays[k].astype(np.float64) for k in ("w1", "b1", "w2", "b2", "mean", "scale")}
    net = MLP(**f64, classes=tuple(str(c) for c in arrays["classes"]), meta=meta)
    d, h = net.w1.shape
    if net.b1.shape != (h,) or net.w2.shape[0] != h or net.mean.shape != (d,) \
            or net.w2.shape[1] != len(net.classes):
        raise VisionError(f"{path}: inconsistent weight shapes")
    return net
