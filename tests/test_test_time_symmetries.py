"""benchmarks/test_time_symmetries.py: the maps of a transformed image, brought back, are the maps of
the image (the conventions of training's augmentation), and averaging an equivariant network changes nothing."""


import numpy as np
import torch

from ssargsim.perception.grasping.maps import GraspMaps
from ssargsim.perception.grasping.targets import rectangle_maps
from ssargsim.perception.structures import GraspRectangles
from ssargsim.training.argnet import _symmetry
import benchmark_scripts


def _module():
    return benchmark_scripts.load("test_time_symmetries")


def _maps(grasps: GraspRectangles, side: int) -> GraspMaps:
    maps = torch.from_numpy(rectangle_maps(grasps, (side, side)))[None]
    return GraspMaps(*(maps[:, i:i + 1] for i in range(4)))


def test_the_target_maps_of_each_augmented_sample_come_back_to_the_original():
    module, side = _module(), 41  # odd: a flip maps pixel centres onto pixel centres
    grasps = GraspRectangles(np.array([[10.0, 26.0]]), np.array([0.3]), np.array([12.0]), np.array([6.0]))
    original = _maps(grasps, side)
    for k in module.SYMMETRIES:
        _, moved = _symmetry(np.zeros((side, side), np.float32), grasps, k)
        back = module.restored(_maps(moved, side), k)
        inside = (original.quality > 0) & (back.quality > 0)
        assert inside.sum() >= 0.9 * (original.quality > 0).sum()  # rasterised alike, up to boundary pixels
        for restored, expected in zip(back[1:3], original[1:3]):  # cos 2θ, sin 2θ
            torch.testing.assert_close(restored[inside], expected[inside])


def test_averaging_a_network_that_commutes_with_the_symmetries_changes_nothing():
    module = _module()

    class Isotropic(torch.nn.Module):  # quality and width from the image, angle channels zero
        def forward(self, images):
            zero = torch.zeros_like(images)
            return GraspMaps(images, zero, zero, 2 * images)

    images = torch.rand(2, 1, 16, 16)
    averaged = module.SymmetryAverage(Isotropic())(images)
    torch.testing.assert_close(averaged.quality, images)
    torch.testing.assert_close(averaged.width, 2 * images)
