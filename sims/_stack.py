"""Fixed-size float arrays on the stack of a compiled function.

The engine's loop keeps its per-sample vectors (plant state, controller state, y, u, the
RK4 stages ...) in arrays of compile-time size made by :func:`stack_array`: they live on
the kernel's stack, carry no reference count and cannot alias the output arrays, so after
inlining LLVM keeps them in registers. Heap arrays in the same place cost ~7x (measured in
``bench/bench_engine.py``). Such an array must never leave the function that made it.
"""

from __future__ import annotations

import numpy as np
from numba import types
from numba.core import cgutils, config
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array


@intrinsic
def stack_array(typingctx, size):
    """``np.empty(size)`` on the stack; ``size`` must be a compile-time integer constant."""
    if not isinstance(size, types.IntegerLiteral):
        return None
    n = size.literal_value
    array_type = types.Array(types.float64, 1, "C")

    def codegen(context, builder, signature, args):
        ary = context.make_array(array_type)(context, builder)
        # alloca in the entry block: one slot per kernel call, never per loop iteration
        data = cgutils.alloca_once(builder, context.get_data_type(types.float64),
                                   size=max(n, 1))
        intp = context.get_value_type(types.intp)
        populate_array(ary, data=data, shape=[intp(n)], strides=[intp(8)],
                       itemsize=intp(8), meminfo=None)
        return ary._getvalue()

    return array_type(size), codegen


if config.DISABLE_JIT:  # NUMBA_DISABLE_JIT=1 (debugging, bench/mutation.py): plain numpy
    def stack_array(size: int) -> np.ndarray:  # type: ignore[no-redef]  # noqa: F811
        """``np.empty(size)``: the interpreted loop's per-sample vector."""
        return np.empty(size)
