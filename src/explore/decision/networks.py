"""Q-networks: a feature extractor and a dueling head (thesis 3.3.4, tables 3.2-3.3, 4.4.3).

Input: uint8 [B, C, H, W] (the state image), scaled to [0, 1] inside. Output: Q [B, N_A] =
V + A - mean_a A (dueling aggregation, per sample, over actions).

- thesis_cnn: table 3.2 (5x5 conv 32 and 64, stride 1, SAME, each followed by ReLU and 2x2
  max-pool) and table 3.3 (FC 64 (H/4) (W/4) -> 512 -> 256, then V 256 -> 1 and A 256 -> N_A;
  the thesis's 4 l_w l_h / T^2 input dimension is exactly 64 channels at a quarter of each side).
- resnet: a residual extractor (thesis 4.4.3 deepens the convolutions with ResNet blocks), the
  IMPALA-CNN layout (Espeholt et al. 2018) that is standard for RL from images: three stages of
  conv 3x3 + max-pool 3x3/2 + two residual blocks, 32, 64 and 64 channels, no normalisation (batch
  statistics would differ between the online and the target net), then the same FC head.
- qmap: fully convolutional (thesis 5.2 D: not tied to one map size): a thin 3x3 stem at input
  resolution, max-pooled to the action grid (the input side over the action side, 2 for 64 px
  and 32 x 32 actions), dilated 3x3 convolutions (dilations 1, 2, 4, 8: a receptive field of 31
  action cells) and a 1x1 convolution giving the advantage of every action cell in place; V from
  the mean and max of the features over the grid. The same weights run on any input size, the
  action grid following it. A few tens of thousands of weights instead of millions.
Register more with @register("name").
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch
from torch import nn

NETWORKS: dict[str, Callable[[tuple[int, int, int], int], nn.Module]] = {}


def register(name: str) -> Callable:
    def deco(cls: Callable) -> Callable:
        NETWORKS[name] = cls
        return cls

    return deco


def make_network(name: str, in_shape: tuple[int, int, int], n_actions: int) -> nn.Module:
    if name not in NETWORKS:
        raise ValueError(f"network: unknown '{name}' (known: {', '.join(sorted(NETWORKS))})")
    return NETWORKS[name](tuple(in_shape), n_actions)


def dueling(value: torch.Tensor, advantage: torch.Tensor) -> torch.Tensor:
    """Q = V + A - mean over actions of A, per sample ([B, 1], [B, N_A] -> [B, N_A])."""
    return value + advantage - advantage.mean(dim=1, keepdim=True)


class DuelingHead(nn.Module):
    """FC 512 -> 256 (table 3.3), then V (256 -> 1) and A (256 -> N_A)."""

    def __init__(self, n_features: int, n_actions: int) -> None:
        super().__init__()
        self.body = nn.Sequential(
            nn.Linear(n_features, 512), nn.ReLU(), nn.Linear(512, 256), nn.ReLU()
        )
        self.value = nn.Linear(256, 1)
        self.advantage = nn.Linear(256, n_actions)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        h = self.body(features)
        return dueling(self.value(h), self.advantage(h))


def _as_input(x: torch.Tensor) -> torch.Tensor:
    return x.float() / 255.0 if x.dtype == torch.uint8 else x


@register("thesis_cnn")
class ThesisCNN(nn.Module):
    def __init__(self, in_shape: tuple[int, int, int], n_actions: int) -> None:
        super().__init__()
        c, h, w = in_shape
        self.features = nn.Sequential(
            nn.Conv2d(c, 32, 5, stride=1, padding=2),
            nn.ReLU(),
            nn.MaxPool2d(2),
            nn.Conv2d(32, 64, 5, stride=1, padding=2),
            nn.ReLU(),
            nn.MaxPool2d(2),
            nn.Flatten(),
        )
        self.head = DuelingHead(64 * (h // 4) * (w // 4), n_actions)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.features(_as_input(x)))


class _Residual(nn.Module):
    def __init__(self, channels: int) -> None:
        super().__init__()
        self.conv0 = nn.Conv2d(channels, channels, 3, padding=1)
        self.conv1 = nn.Conv2d(channels, channels, 3, padding=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.conv1(torch.relu(self.conv0(torch.relu(x))))


@register("resnet")
class ResNet(nn.Module):
    def __init__(
        self,
        in_shape: tuple[int, int, int],
        n_actions: int,
        channels: tuple[int, ...] = (32, 64, 64),
    ) -> None:
        super().__init__()
        c, h, w = in_shape
        layers: list[nn.Module] = []
        for out in channels:
            layers += [
                nn.Conv2d(c, out, 3, padding=1),
                nn.MaxPool2d(3, stride=2, padding=1),
                _Residual(out),
                _Residual(out),
            ]
            c = out
            h, w = (h + 1) // 2, (w + 1) // 2
        layers += [nn.ReLU(), nn.Flatten()]
        self.features = nn.Sequential(*layers)
        self.head = DuelingHead(c * h * w, n_actions)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.features(_as_input(x)))


@register("qmap")
class QMap(nn.Module):
    # The same weights serve any input size: checkpoints compare metres per pixel, not sizes.
    size_agnostic = True

    def __init__(
        self,
        in_shape: tuple[int, int, int],
        n_actions: int,
        channels: int = 32,
        dilations: tuple[int, ...] = (1, 2, 4, 8),
    ) -> None:
        super().__init__()
        c, h, w = in_shape
        stride = math.isqrt(max(1, h * w // max(1, n_actions)))
        if stride * stride * n_actions != h * w or h % stride or w % stride:
            raise ValueError(
                f"qmap: {n_actions} actions are not a grid over the {h} x {w} input "
                "(input side / action side must be a whole number)"
            )
        self.stride = stride
        # One thin convolution at input resolution (the expensive place), the rest on the grid.
        self.stem = nn.Sequential(nn.Conv2d(c, channels // 2, 3, padding=1), nn.ReLU())
        self.down = nn.Sequential(
            nn.MaxPool2d(stride) if stride > 1 else nn.Identity(),
            nn.Conv2d(channels // 2, channels, 3, padding=1),
            nn.ReLU(),
        )
        context: list[nn.Module] = []
        for d in dilations:
            context += [nn.Conv2d(channels, channels, 3, padding=d, dilation=d), nn.ReLU()]
        self.context = nn.Sequential(*context)
        self.advantage = nn.Conv2d(channels, 1, 1)
        self.value = nn.Sequential(nn.Linear(2 * channels, 64), nn.ReLU(), nn.Linear(64, 1))

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """[B, channels, H / stride, W / stride]: one feature vector per action cell."""
        return self.context(self.down(self.stem(_as_input(x))))

    def advantage_map(self, x: torch.Tensor) -> torch.Tensor:
        """A before the dueling mean, [B, H / stride, W / stride] (row = iy, column = ix)."""
        return self.advantage(self.features(x))[:, 0]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        f = self.features(x)
        # Row-major over (iy, ix): action index iy * nx + ix, as explore.decision.actions.
        a = self.advantage(f).flatten(1)
        v = self.value(torch.cat([f.mean(dim=(2, 3)), f.amax(dim=(2, 3))], dim=1))
        return dueling(v, a)
