"""A software prefetch for the compiled kernel: ask for an array element's cache line before it is read.

numba has no prefetch of its own; :func:`prefetch` emits LLVM's ``llvm.prefetch`` (on x86 ``prefetcht0``).
It never faults, changes no value and, outside a compiled function, is not callable. The kernel requests the
Q row of a lane's next turn at the end of the lane's agent-step (:func:`kcf.sim.kernel._prepare_turn`), so
that the row arrives while the other lanes play (:func:`kcf.sim.kernel.run_lanes`).
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

READ, KEEP_IN_ALL_CACHES, DATA_CACHE = 0, 3, 1  # llvm.prefetch's rw, locality and cache-type arguments


@intrinsic
def prefetch(typing_context, array, index):
    """Prefetch the cache line holding ``array[index]`` (a 1-d array, an index inside it) for reading."""
    signature = types.void(array, index)

    def codegen(context, builder, signature, arguments):
        array_type = signature.args[0]
        view = context.make_array(array_type)(context, builder, arguments[0])
        index = [arguments[1]]
        pointer = cgutils.get_item_pointer(context, builder, array_type, view, index, wraparound=False)
        byte_pointer, int32 = ir.IntType(8).as_pointer(), ir.IntType(32)
        function_type = ir.FunctionType(ir.VoidType(), [byte_pointer, int32, int32, int32])
        function = cgutils.get_or_insert_function(builder.module, function_type, "llvm.prefetch.p0")
        flags = [int32(READ), int32(KEEP_IN_ALL_CACHES), int32(DATA_CACHE)]
        builder.call(function, [builder.bitcast(pointer, byte_pointer), *flags])
        return context.get_dummy_value()

    return signature, codegen
