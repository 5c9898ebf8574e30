"""Fixtures shared by the test modules."""

import pytest


@pytest.fixture
def seeded_one_thread():
    """torch seeded, and on one thread for the test: the networks' tensors here are small, and on a
    busy machine a team of threads stalls."""
    import torch  # here, not at collection: most modules never load torch

    threads = torch.get_num_threads()
    torch.manual_seed(0)
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
