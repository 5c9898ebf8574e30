"""ARG-Net, Baseline and GR-ConvNet: shapes, CBAM by hand, loss, decoding and a few training steps."""

import math

import numpy as np
import pytest
import torch

from ssargsim.errors import ConfigError, InputError
from ssargsim.perception.grasping.decoding import centroid_weight
from ssargsim.perception.grasping import (
    CBAM, ARGNet, ArgNetConfig, ChannelAttention, DecodeConfig, GRConvNet, GRConvNetConfig, GraspMaps, LossConfig,
    SpatialAttention, build_network, count_parameters, decode_grasps, fold_batch_norm, grasp_loss,
)

SMALL = {"channels": 8}
MODELS = {
    "arg-net": lambda k: ArgNetConfig(input_channels=k, **SMALL),
    "baseline": lambda k: ArgNetConfig(input_channels=k, attention=False, **SMALL),
    "gr-convnet": lambda k: GRConvNetConfig(input_channels=k, **SMALL),
}


pytestmark = pytest.mark.usefixtures("seeded_one_thread")


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("channels", [1, 4])
def test_every_head_has_the_input_size(name, channels):
    model = build_network(MODELS[name](channels))
    maps = model(torch.rand(2, channels, 40, 56) * 2 - 1)
    assert isinstance(maps, GraspMaps)
    assert [tuple(m.shape) for m in maps] == [(2, 1, 40, 56)] * 4


@pytest.mark.parametrize("config", [ArgNetConfig(), ArgNetConfig(attention=False), GRConvNetConfig()])
def test_the_paper_size_at_c_32(config):
    with torch.inference_mode():
        maps = build_network(config).eval()(torch.zeros(1, 1, 240, 240))
    assert [tuple(m.shape) for m in maps] == [(1, 1, 240, 240)] * 4


@pytest.mark.parametrize("name", MODELS)
def test_folding_the_batch_norms_keeps_the_output(name):
    model = build_network(MODELS[name](1))
    model(torch.randn(4, 1, 32, 32))  # training mode: the running statistics move away from (0, 1)
    folded = fold_batch_norm(model)
    assert model.training and not any(isinstance(m, torch.nn.BatchNorm2d) for m in folded.modules())
    image = torch.randn(2, 1, 32, 32)
    with torch.inference_mode():
        for plain, fast in zip(model.eval()(image), folded(image)):
            torch.testing.assert_close(fast, plain, rtol=1e-4, atol=1e-5)


def test_the_sigmoid_quality_head_is_in_0_1():
    maps = ARGNet(ArgNetConfig(sigmoid_quality=True, **SMALL))(torch.randn(1, 1, 16, 16) * 10)
    assert 0.0 < maps.quality.min() and maps.quality.max() < 1.0


@pytest.mark.parametrize("name, bad", [("arg-net", (36, 40)), ("baseline", (41, 40)), ("gr-convnet", (30, 31))])
def test_sizes_off_the_multiple_are_refused(name, bad):
    model = build_network(MODELS[name](1))
    with pytest.raises(InputError, match="multiples of"):
        model(torch.zeros(1, 1, *bad))
    with pytest.raises(InputError, match="expected an image"):
        model(torch.zeros(1, 4, 32, 32))


def test_the_baseline_is_arg_net_without_cbam():
    def attention_modules(model):
        return sum(isinstance(m, CBAM) for m in model.modules())

    assert attention_modules(ARGNet(ArgNetConfig(**SMALL))) == 5
    assert attention_modules(ARGNet(ArgNetConfig(attention=False, **SMALL))) == 0
    assert count_parameters(ARGNet(ArgNetConfig(attention=False))) < count_parameters(ARGNet())


def test_gr_convnet_has_the_reference_parameter_count():
    c, k = 32, 4  # the reference's RGB-D input; every convolution has a bias, every BN two vectors
    expected = (
        (k * c * 81 + c) + 2 * c
        + (c * 2 * c * 16 + 2 * c) + 4 * c
        + (2 * c * 4 * c * 16 + 4 * c) + 8 * c
        + 5 * (2 * (4 * c * 4 * c * 9 + 4 * c) + 4 * 4 * c)
        + (4 * c * 2 * c * 16 + 2 * c) + 4 * c
        + (2 * c * c * 16 + c) + 2 * c
        + (c * c * 81 + c)
        + 4 * (c * 4 + 1)
    )
    assert count_parameters(GRConvNet(GRConvNetConfig(input_channels=k))) == expected


def _set(parameter, values):
    with torch.no_grad():
        parameter.copy_(torch.tensor(values, dtype=torch.float32).reshape(parameter.shape))


# Two channels on 2x2 pixels: F[0] = [[1, 2], [3, 4]], F[1] = [[0, -1], [2, 3]].
FEATURES = torch.tensor([[[[1.0, 2.0], [3.0, 4.0]], [[0.0, -1.0], [2.0, 3.0]]]])


def _channel_attention():
    module = ChannelAttention(channels=2, reduction=2)  # MLP 2 -> 1 -> 2
    _set(module.mlp[0].weight, [1.0, -1.0])
    _set(module.mlp[0].bias, [0.0])
    _set(module.mlp[2].weight, [1.0, 2.0])
    _set(module.mlp[2].bias, [0.0, 0.0])
    return module


def _spatial_attention():
    module = SpatialAttention(kernel_size=7)
    weight = np.zeros((1, 2, 7, 7))
    weight[0, 0, 3, 3] = 1.0  # the average map at the pixel itself
    weight[0, 1, 3, 4] = 0.5  # half the max map one column to the right (0 beyond the border)
    _set(module.conv.weight, weight)
    return module


def _sigmoid(x):
    return 1.0 / (1.0 + np.exp(-np.asarray(x, dtype=np.float64)))


def test_channel_attention_by_hand():
    # AvgPool = (2.5, 1.0), MaxPool = (4, 3); MLP(v) = relu(v0 - v1) * (1, 2):
    # MLP(avg) = 1.5 * (1, 2) = (1.5, 3), MLP(max) = 1 * (1, 2) = (1, 2); Eq. 3 weights sigmoid(2.5, 5).
    expected = FEATURES.numpy() * _sigmoid([2.5, 5.0])[None, :, None, None]
    np.testing.assert_allclose(_channel_attention()(FEATURES).detach().numpy(), expected, rtol=1e-6)


def test_spatial_attention_by_hand():
    # Channel mean [[0.5, 0.5], [2.5, 3.5]], channel max [[1, 2], [3, 4]];
    # logits = mean + 0.5 * max one column right = [[0.5 + 1, 0.5 + 0], [2.5 + 2, 3.5 + 0]] (Eq. 4).
    expected = FEATURES.numpy() * _sigmoid([[1.5, 0.5], [4.5, 3.5]])[None, None]
    np.testing.assert_allclose(_spatial_attention()(FEATURES).detach().numpy(), expected, rtol=1e-6)


def test_cbam_is_spatial_after_channel_attention():
    cbam = CBAM(channels=2, reduction=2, spatial_kernel=7)
    cbam.channel, cbam.spatial = _channel_attention(), _spatial_attention()
    fc = FEATURES.numpy()[0] * _sigmoid([2.5, 5.0])[:, None, None]
    mean, peak = fc.mean(axis=0), fc.max(axis=0)
    logits = mean + 0.5 * np.pad(peak[:, 1:], ((0, 0), (0, 1)))
    np.testing.assert_allclose(cbam(FEATURES).detach().numpy()[0], fc * _sigmoid(logits), rtol=1e-6)


def _maps(quality, angle=0.0, width=0.2):
    q = torch.as_tensor(quality, dtype=torch.float32)[None, None]
    theta = torch.as_tensor(angle, dtype=torch.float32) * torch.ones_like(q)
    return GraspMaps(q, torch.cos(2 * theta), torch.sin(2 * theta), torch.full_like(q, width))


def _two_peaks():
    rows, cols = np.mgrid[0:96, 0:96]
    def blob(r, c):
        return np.exp(-((rows - r) ** 2 + (cols - c) ** 2) / (2 * 4.0 ** 2))
    return 1.0 * blob(20, 24) + 0.7 * blob(64, 70)


def test_top_1_is_the_higher_peak_and_top_2_finds_the_other():
    maps = _maps(_two_peaks())
    best = decode_grasps(maps)
    assert (best.rows.tolist(), best.cols.tolist()) == ([20], [24])
    both = decode_grasps(maps, DecodeConfig(max_grasps=2))
    assert (both.rows.tolist(), both.cols.tolist()) == ([20, 64], [24, 70])
    assert both.qualities[0] > both.qualities[1] > 0.2
    np.testing.assert_allclose(both.widths, 0.2 * 150.0, rtol=1e-5)


def test_the_mask_picks_the_peak_inside_it():
    mask = np.zeros((96, 96), dtype=bool)
    mask[50:80, 55:85] = True
    peaks = decode_grasps(_maps(_two_peaks()), DecodeConfig(max_grasps=2), mask=mask)
    assert (peaks.rows.tolist(), peaks.cols.tolist()) == ([64], [70])
    assert len(decode_grasps(_maps(_two_peaks()), mask=np.zeros((96, 96), dtype=bool))) == 0
    with pytest.raises(InputError, match="mask"):
        decode_grasps(_maps(_two_peaks()), mask=mask.astype(np.uint8))


def test_the_centroid_prior_is_a_gaussian_in_rms_radii_of_the_mask():
    mask = np.zeros((3, 5), dtype=bool)
    mask[0, :] = True  # centroid (row 0, col 2), RMS radius sqrt((4 + 1 + 0 + 1 + 4) / 5) = sqrt(2) px
    weight = centroid_weight(mask, 1.0)
    assert weight[0, 2] == pytest.approx(1.0)
    assert weight[0, 0] == pytest.approx(np.exp(-4 / (2 * 2)))  # d = 2 px, sigma = sqrt(2) px
    assert weight[2, 2] == pytest.approx(np.exp(-4 / (2 * 2)))  # off the mask too, by distance alone
    assert centroid_weight(mask, 2.0)[0, 0] == pytest.approx(np.exp(-4 / (2 * 8)))


def test_the_centroid_prior_moves_the_grasp_along_a_bar_to_its_middle():
    rows, cols = np.mgrid[0:96, 0:96]
    bar = (rows >= 40) & (rows < 56)  # the whole width: centroid (47.5, 47.5)
    end = np.exp(-((rows - 48) ** 2 + (cols - 6) ** 2) / (2 * 4.0 ** 2))
    middle = np.exp(-((rows - 48) ** 2 + (cols - 48) ** 2) / (2 * 4.0 ** 2))
    maps = _maps(1.0 * end + 0.8 * middle)
    assert decode_grasps(maps, mask=bar).cols.tolist() == [6]  # the paper's decoding: the higher peak
    centred = decode_grasps(maps, DecodeConfig(centroid_prior=1.0), mask=bar)
    assert centred.cols.tolist() == [48] and centred.qualities[0] < 0.8  # the weighted quality
    assert decode_grasps(maps, DecodeConfig(centroid_prior=1.0)).cols.tolist() == [6]  # no mask: off
    with pytest.raises(ConfigError, match="centroid_prior"):
        DecodeConfig(centroid_prior=0.0)


def test_peaks_closer_than_min_distance_are_suppressed():
    q = np.zeros((64, 64))
    q[30, 30], q[30, 40], q[30, 55] = 1.0, 0.9, 0.8
    peaks = decode_grasps(_maps(q), DecodeConfig(quality_sigma=0.0, min_distance=12, max_grasps=3))
    assert peaks.cols.tolist() == [30, 55]


@pytest.mark.parametrize("degrees", [89.0, -89.0])
def test_angles_near_90_degrees_do_not_wrap(degrees):
    peaks = decode_grasps(_maps(_two_peaks(), angle=math.radians(degrees)))
    assert math.degrees(peaks.angles[0]) == pytest.approx(degrees, abs=1e-3)


def test_smoothing_across_the_90_degree_wrap_stays_near_90():
    angle = np.where(np.arange(96) < 24, math.radians(89.0), math.radians(-89.0))[None, :].repeat(96, axis=0)
    peaks = decode_grasps(_maps(_two_peaks(), angle=torch.tensor(angle)))  # the peak sits on the boundary
    assert abs(math.degrees(peaks.angles[0])) > 88.0  # averaging the angles would give about 0


def test_identical_prediction_and_target_cost_nothing():
    target = _maps(np.random.default_rng(0).random((16, 16)))
    loss = grasp_loss(target, target)
    assert [float(x) for x in loss] == [0.0] * 5


def test_the_loss_is_smooth_l1_per_head_and_weighted():
    target = _maps(np.zeros((8, 8)), width=0.0)
    prediction = GraspMaps(target.quality + 0.5, target.cos, target.sin - 3.0, target.width)
    loss = grasp_loss(prediction, target, LossConfig(sin_weight=2.0))
    assert float(loss.quality) == pytest.approx(0.5 * 0.5 ** 2)  # quadratic below beta = 1
    assert float(loss.sin) == pytest.approx(3.0 - 0.5)  # linear above
    assert float(loss.cos) == float(loss.width) == 0.0
    assert float(loss.total) == pytest.approx(0.125 + 2.0 * 2.5)


def test_pixel_weight_restricts_the_loss_to_the_mask():
    target = _maps(np.zeros((8, 8)))
    quality = target.quality.clone()
    quality[..., :4] = 0.5  # wrong only in the left half
    weight = torch.zeros_like(quality)
    weight[..., 4:] = 1.0
    assert float(grasp_loss(target._replace(quality=quality), target, pixel_weight=weight).total) == 0.0
    weight[..., 0] = 1.0  # one wrong column among five weighted ones
    assert float(grasp_loss(target._replace(quality=quality), target, pixel_weight=weight).quality) == \
        pytest.approx(0.125 / 5)
    with pytest.raises(InputError, match="expected both"):
        grasp_loss(target, _maps(np.zeros((8, 9))))


def test_positive_pixels_weigh_positive_weight_in_every_mean():
    quality = np.zeros((4, 4))
    quality[0, 0] = 1.0  # one grasp pixel among 16
    target = _maps(quality, width=0.0)
    prediction = GraspMaps(torch.zeros_like(target.quality), target.cos, target.sin, target.width + 0.5)
    loss = grasp_loss(prediction, target, LossConfig(positive_weight=5.0))
    # quality: only the grasp pixel is wrong (by 1): 5 x 0.5 / (5 + 15); width: all wrong by 0.5
    assert float(loss.quality) == pytest.approx(2.5 / 20.0)
    assert float(loss.width) == pytest.approx(0.125)
    assert float(grasp_loss(prediction, target).quality) == pytest.approx(0.5 / 16.0)


@pytest.mark.parametrize("name", MODELS)
def test_a_few_adam_steps_reduce_the_loss(name):
    model = build_network(MODELS[name](1))
    image = torch.rand(4, 1, 32, 32) * 2 - 1
    target = _maps(np.zeros((32, 32)))
    target = GraspMaps(*(m.repeat(4, 1, 1, 1) for m in target))
    optimiser = torch.optim.Adam(model.parameters(), lr=1e-3)
    losses = []
    for _ in range(6):
        optimiser.zero_grad()
        loss = grasp_loss(model(image), target).total
        loss.backward()
        optimiser.step()
        losses.append(loss.item())
    assert losses[-1] < 0.7 * losses[0]


@pytest.mark.parametrize("config, field", [
    (lambda: ArgNetConfig(channels=0), "channels"),
    (lambda: ArgNetConfig(bottleneck_ratio=3), "bottleneck_ratio"),
    (lambda: ArgNetConfig(spatial_kernel=6), "spatial_kernel"),
    (lambda: ArgNetConfig(dropout=1.0), "dropout"),
    (lambda: ArgNetConfig(attention=1), "attention"),
    (lambda: GRConvNetConfig(residual_blocks=0), "residual_blocks"),
    (lambda: LossConfig(beta=0.0), "beta"),
    (lambda: LossConfig(positive_weight=0.0), "positive_weight"),
    (lambda: DecodeConfig(quality_sigma=-1.0), "quality_sigma"),
    (lambda: DecodeConfig(max_grasps=0), "max_grasps"),
])
def test_configs_refuse_bad_values(config, field):
    with pytest.raises(ConfigError, match=field):
        config()
