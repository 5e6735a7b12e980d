"""``np.empty``, ``np.zeros`` and flat views for the compiled kernel, generated in place.

numba compiles its ``np.empty`` and ``np.zeros`` as separate functions, one per
signature (shape type and dtype), each with its own LLVM optimization and machine
code: the default scene's first step compiled 13 of them (with their own
``np.zeros`` fills). These intrinsics emit the
same allocation (numba's ``_empty_nd_impl``, then a memset for :func:`zeros`) into the
caller, so they add no compiled function. The arrays are the same C-contiguous NumPy
arrays. :func:`flat` is ``a.reshape(-1)`` of a C-contiguous array without numba's
general reshape (a shape check, a call and an error path at each use). They use helpers
private to numba (``numba.np.arrayobj``); the kernel's tests exercise every call.
"""

from __future__ import annotations

from numba.core import cgutils, types
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic
from numba.np.arrayobj import _empty_nd_impl, _parse_empty_args, make_array, populate_array

__all__ = ["empty", "zeros", "flat"]


def _array_type(shape, dtype):
    if isinstance(shape, types.Integer):
        ndim = 1
    elif isinstance(shape, types.UniTuple) and isinstance(shape.dtype, types.Integer):
        ndim = shape.count
    else:
        return None
    if not isinstance(dtype, types.NumberClass):
        return None
    return types.Array(dtype.instance_type, ndim, "C")


def _allocate(shape, dtype, zero):
    arr = _array_type(shape, dtype)
    if arr is None:
        return None

    def codegen(context, builder, sig, args):
        arrtype, shapes = _parse_empty_args(context, builder, sig, args)
        ary = _empty_nd_impl(context, builder, arrtype, shapes)
        if zero:
            cgutils.memset(builder, ary.data, builder.mul(ary.itemsize, ary.nitems), 0)
        return ary._getvalue()

    return arr(shape, dtype), codegen


@intrinsic
def empty(typingctx, shape, dtype):
    """``np.empty(shape, dtype)`` (shape: an integer or a tuple of integers; dtype: a
    NumPy scalar type such as ``np.float64``), uninitialised."""
    return _allocate(shape, dtype, False)


@intrinsic
def zeros(typingctx, shape, dtype):
    """``np.zeros(shape, dtype)``, as :func:`empty`."""
    return _allocate(shape, dtype, True)


@intrinsic
def flat(typingctx, a):
    """``a.reshape(-1)`` of a C-contiguous array: a 1-D view of the same memory."""
    if not (isinstance(a, types.Array) and a.layout == "C"):
        return None
    ret = types.Array(a.dtype, 1, "C")

    def codegen(context, builder, sig, args):
        ary = make_array(sig.args[0])(context, builder, args[0])
        out = make_array(ret)(context, builder)
        populate_array(out, data=ary.data, shape=[ary.nitems], strides=[ary.itemsize],
                       itemsize=ary.itemsize, meminfo=ary.meminfo, parent=ary.parent)
        return impl_ret_borrowed(context, builder, ret, out._getvalue())

    return ret(a), codegen
