"""SS-Net's Swin backbone and the rival's ResNet, with the FPN: configuration, the windowed attention
torchvision's Swin blocks do (partition / merge, shifted-window mask, padding) and feature shapes."""

import pytest
import torch
from torchvision.models.swin_transformer import shifted_window_attention

from ssargsim.errors import ConfigError, InputError
from ssargsim.perception.segmentation import MaskRCNNConfig, ResNetConfig, SSNetConfig, SwinConfig
from ssargsim.perception.segmentation.backbone import FPNBackbone, SwinBackbone, resnet_body

TINY_SWIN = SwinConfig(embed_dim=16, num_heads=(1, 2, 4, 8), stochastic_depth=0.0)


pytestmark = pytest.mark.usefixtures("seeded_one_thread")


@pytest.mark.parametrize("make, message", [
    (lambda: SSNetConfig(input_channels=1), r"SSNetConfig.input_channels = 1: expected 3 \(RGB\) or 4 \(RGB-D\)"),
    (lambda: MaskRCNNConfig(input_channels=2), r"MaskRCNNConfig.input_channels = 2"),
    (lambda: SwinConfig(depths=(2, 2, 2)), r"SwinConfig.depths = \(2, 2, 2\): expected four positive integers"),
    (lambda: SwinConfig(num_heads=(5, 6, 12, 24)), r"SwinConfig.num_heads .* stage 0 has 48"),
    (lambda: SwinConfig(stochastic_depth=1.0), r"SwinConfig.stochastic_depth = 1.0: expected a probability"),
    (lambda: ResNetConfig(depth=101), r"ResNetConfig.depth = 101: expected 18, 34 or 50"),
    (lambda: ResNetConfig(norm="frozen"), r"ResNetConfig.norm = 'frozen'"),
    (lambda: SSNetConfig(swin=ResNetConfig()), r"SSNetConfig.swin = .*: expected a SwinConfig"),
])
def test_configs_name_the_field_and_what_they_expect(make, message):
    with pytest.raises(ConfigError, match=message):
        make()


def _identity_attention(tokens, window, shift, bias):
    """torchvision's windowed attention with q = k = 0 (or any), v and the projection the identity:
    each output token is the attention-weighted mean of the input tokens it attends to."""
    channels = tokens.shape[-1]
    qkv = torch.cat([torch.zeros(2 * channels, channels), torch.eye(channels)])
    return shifted_window_attention(tokens, qkv, torch.eye(channels), bias, window, 1, shift, training=False)


def _blocks(config=SwinConfig()):
    return [block for stage in SwinBackbone(config, 3).stages for block in stage]


def test_the_backbone_alternates_regular_and_shifted_windows_with_a_relative_position_bias():
    for index, block in enumerate(_blocks()):
        assert block.attn.window_size == [7, 7]
        assert block.attn.shift_size == ([3, 3] if index % 2 else [0, 0])
        assert block.attn.relative_position_bias_table.shape == (13 * 13, block.attn.num_heads)


@pytest.mark.parametrize("height, width", [(72, 128), (9, 16), (13, 19), (7, 7)])
def test_window_partition_and_merge_round_trip_with_padding(height, width):
    """A bias that lets each token attend only to itself makes the attention the identity: what comes
    out is the input exactly after padding to window multiples (288x512 / 4 = 72x128 pads to 77x133),
    rolling, partitioning, merging, rolling back and cropping."""
    tokens = torch.randn(2, height, width, 8)
    for block in _blocks()[:2]:
        window, shift = block.attn.window_size, block.attn.shift_size
        n = window[0] * window[1]
        only_self = torch.full((n, n), float("-inf")).fill_diagonal_(0.0)[None, None]
        assert torch.equal(_identity_attention(tokens, window, shift, only_self), tokens)


def _blocks_of(size, shift, window):
    """Window block of each coordinate once the shifted partition is undone: [0, s), [s, s + w), ..."""
    return [(i - shift) // window for i in range(size)]


def test_a_shifted_window_does_not_mix_tokens_the_roll_brought_together():
    """One-hot tokens, uniform attention: the tokens a token draws from are exactly those of its
    shifted window; the roll puts the image's opposite edges in one padded window, the mask keeps
    them apart (torchvision adds -100 to the masked logits: their weights are about e^-100)."""
    height, width = 10, 12  # padded to 14 x 14, two windows of 7 each way
    block = _blocks()[1]
    window, shift = block.attn.window_size, block.attn.shift_size
    tokens = torch.eye(height * width).reshape(1, height, width, height * width)
    out = _identity_attention(tokens, window, shift, torch.zeros(1, 1, 49, 49))[0]
    rows = _blocks_of(height, shift[0], window[0])
    cols = _blocks_of(width, shift[1], window[1])
    for y in range(height):
        for x in range(width):
            drawn = out[y, x].reshape(height, width) > 1e-6
            expected = torch.tensor([[rows[v] == rows[y] and cols[u] == cols[x] for u in range(width)]
                                     for v in range(height)])
            assert torch.equal(drawn, expected), (y, x)
    assert out[0, 0].reshape(height, width)[-1, -1] < 1e-30  # opposite corners share a padded window, not attention
    unshifted = _identity_attention(tokens, window, [0, 0], torch.zeros(1, 1, 49, 49))[0]
    assert unshifted[0, 0].reshape(height, width)[6, 6] > 0 and unshifted[0, 0].reshape(height, width)[7, 0] == 0


@pytest.mark.parametrize("channels", [3, 4])
def test_every_stage_and_fpn_level_at_the_deployed_size(channels):
    body = SwinBackbone(SwinConfig(), channels)
    model = FPNBackbone(body, body.out_channels, 64).eval()
    with torch.inference_mode():
        stages = body(torch.rand(1, channels, 288, 512))
        levels = model(torch.rand(1, channels, 288, 512))
    assert {k: tuple(v.shape) for k, v in stages.items()} == {
        "0": (1, 48, 72, 128), "1": (1, 96, 36, 64), "2": (1, 192, 18, 32), "3": (1, 384, 9, 16)}
    assert {k: tuple(v.shape) for k, v in levels.items()} == {
        "0": (1, 64, 72, 128), "1": (1, 64, 36, 64), "2": (1, 64, 18, 32), "3": (1, 64, 9, 16), "pool": (1, 64, 5, 8)}
    assert model.out_channels == 64


def test_odd_stage_sizes_are_padded_by_patch_merging():
    features = SwinBackbone(TINY_SWIN, 3)(torch.rand(1, 3, 100, 148))
    assert [tuple(f.shape[2:]) for f in features.values()] == [(25, 37), (13, 19), (7, 10), (4, 5)]


def test_the_backbone_checks_its_input():
    backbone = SwinBackbone(TINY_SWIN, 4)
    with pytest.raises(InputError, match=r"\(B, 4, H, W\)"):
        backbone(torch.rand(1, 3, 64, 64))
    with pytest.raises(InputError, match="multiples of the patch size 4"):
        backbone(torch.rand(1, 4, 62, 64))


@pytest.mark.parametrize("channels", [3, 4])
@pytest.mark.parametrize("norm", ["batch", "group"])
def test_the_rival_resnet_strides(channels, norm):
    body, widths = resnet_body(ResNetConfig(norm=norm), channels)
    features = FPNBackbone(body, widths, 32)(torch.rand(2, channels, 96, 160))
    assert widths == [64, 128, 256, 512]
    assert {k: tuple(v.shape) for k, v in features.items()} == {
        "0": (2, 32, 24, 40), "1": (2, 32, 12, 20), "2": (2, 32, 6, 10), "3": (2, 32, 3, 5), "pool": (2, 32, 2, 3)}
