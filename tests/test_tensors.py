import numpy as np
import torch as th

from sb3_hdc.tensors import to_numpy


class DeviceTensor:
    """A tensor that, like one on a GPU, only becomes numpy through ``.detach().cpu()``."""

    def __init__(self, values: np.ndarray) -> None:
        self.values, self.on_cpu = values, False

    def __array__(self, *args, **kwargs):
        raise TypeError("can't convert cuda:0 device type tensor to numpy. Use Tensor.cpu() first.")

    def detach(self) -> "DeviceTensor":
        return self

    def cpu(self) -> "DeviceTensor":
        moved = DeviceTensor(self.values)
        moved.on_cpu = True
        return moved

    def numpy(self) -> np.ndarray:
        assert self.on_cpu, "numpy() of a tensor still on the device"
        return self.values


def test_a_device_tensor_goes_through_the_cpu():
    assert np.array_equal(to_numpy(DeviceTensor(np.arange(3))), np.arange(3))


def test_a_tensor_that_requires_grad_is_detached():
    tensor = th.ones(3, requires_grad=True)
    assert to_numpy(tensor, np.float64).dtype == np.float64


def test_copy_and_sharing():
    tensor = th.zeros(3)
    shared, copied = to_numpy(tensor), to_numpy(tensor, copy=True)
    tensor += 1
    assert shared.tolist() == [1, 1, 1] and copied.tolist() == [0, 0, 0]
    assert to_numpy([1, 2]).tolist() == [1, 2]
