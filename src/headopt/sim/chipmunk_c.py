"""Calls into Chipmunk's C API from numba-compiled code.

The planar model's step loop (:mod:`headopt.sim.planar_kernel`) is compiled with numba
and drives the Chipmunk library that pymunk ships, without going through Python for each
call. Functions and objects are passed to the compiled code as integer addresses (taken
from pymunk's cffi module); the intrinsics below cast an address to a function pointer of
a fixed signature and call it, or read and write a C field at an address. Addresses are
arguments, never constants, so the compiled code can be cached on disk.

Chipmunk passes its 2-D vectors (``cpVect``, two doubles) by value. On the x86-64 System
V and AArch64 calling conventions a structure of two doubles travels in two consecutive
floating-point registers, exactly like two ``double`` arguments, which is how the
intrinsics declare them; :func:`check_calling_convention` refuses other platforms (e.g.
Windows x64, which passes such structures by reference), and the tests compare every
intrinsic with the same call through cffi.
"""

from __future__ import annotations

import platform

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from pymunk._chipmunk import ffi, lib

__all__ = ["address", "function_address", "check_calling_convention", "call_v_pd",
           "call_d_p", "call_v_ppp", "call_v_pp", "call_p_pp", "call_p_p", "call_v_p",
           "call_v_pdddd",
           "call_p_pddddd", "call_v_pii", "load_i32", "store_i32", "load_i64", "voidptr"]

_I8P = ir.IntType(8).as_pointer()
_F64 = ir.DoubleType()
_I64 = ir.IntType(64)


def check_calling_convention() -> None:
    """Raise unless ``cpVect`` by value is passed like two doubles on this platform."""
    machine = platform.machine().lower()
    system = platform.system()
    ok = (machine in ("x86_64", "amd64") and system != "Windows") or \
        machine in ("aarch64", "arm64")
    if not ok:
        raise RuntimeError(f"headopt's compiled planar loop calls Chipmunk with cpVect "
                           f"arguments as two doubles, which holds on x86-64 System V and "
                           f"AArch64 only, not on {system} {machine}")


def address(cdata) -> int:
    """Address of a cffi pointer as an int."""
    return int(ffi.cast("uintptr_t", cdata))


def function_address(name: str) -> int:
    """Address of one of Chipmunk's (or pymunk's) C functions."""
    return int(ffi.cast("uintptr_t", ffi.addressof(lib, name)))


def _fn(builder, addr, ret, args):
    return builder.inttoptr(addr, ir.FunctionType(ret, args).as_pointer())


def _p(builder, v):
    return builder.inttoptr(v, _I8P)


@intrinsic
def call_v_pd(typingctx, fn, p, d):
    """``void f(void *p, double d)`` at address ``fn``."""
    sig = types.void(types.int64, types.int64, types.float64)

    def codegen(context, builder, signature, args):
        f = _fn(builder, args[0], ir.VoidType(), [_I8P, _F64])
        builder.call(f, [_p(builder, args[1]), args[2]])
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def call_d_p(typingctx, fn, p):
    """``double f(void *p)`` at address ``fn``."""
    sig = types.float64(types.int64, types.int64)

    def codegen(context, builder, signature, args):
        f = _fn(builder, args[0], _F64, [_I8P])
        return builder.call(f, [_p(builder, args[1])])
    return sig, codegen


@intrinsic
def call_v_ppp(typingctx, fn, a, b, c):
    """``void f(void *a, void *b, void *c)`` at address ``fn``."""
    sig = types.void(types.int64, types.int64, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        f = _fn(builder, args[0], ir.VoidType(), [_I8P, _I8P, _I8P])
        builder.call(f, [_p(builder, args[1]), _p(builder, args[2]), _p(builder, args[3])])
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def call_v_pp(typingctx, fn, a, b):
    """``f(void *a, void *b)`` at address ``fn``, any pointer result dropped."""
    sig = types.void(types.int64, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        f = _fn(builder, args[0], ir.VoidType(), [_I8P, _I8P])
        builder.call(f, [_p(builder, args[1]), _p(builder, args[2])])
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def call_p_pp(typingctx, fn, a, b):
    """``void *f(void *a, void *b)`` at address ``fn``; the result as an int."""
    sig = types.int64(types.int64, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        f = _fn(builder, args[0], _I8P, [_I8P, _I8P])
        r = builder.call(f, [_p(builder, args[1]), _p(builder, args[2])])
        return builder.ptrtoint(r, _I64)
    return sig, codegen


@intrinsic
def call_p_p(typingctx, fn, a):
    """``void *f(void *a)`` at address ``fn``; the result as an int."""
    sig = types.int64(types.int64, types.int64)

    def codegen(context, builder, signature, args):
        f = _fn(builder, args[0], _I8P, [_I8P])
        r = builder.call(f, [_p(builder, args[1])])
        return builder.ptrtoint(r, _I64)
    return sig, codegen


@intrinsic
def call_v_p(typingctx, fn, a):
    """``void f(void *a)`` at address ``fn``."""
    sig = types.void(types.int64, types.int64)

    def codegen(context, builder, signature, args):
        f = _fn(builder, args[0], ir.VoidType(), [_I8P])
        builder.call(f, [_p(builder, args[1])])
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def call_v_pdddd(typingctx, fn, p, a, b, c, d):
    """``void f(void *p, cpVect (a, b), cpVect (c, d))`` at address ``fn``."""
    sig = types.void(types.int64, types.int64, types.float64, types.float64, types.float64,
                     types.float64)

    def codegen(context, builder, signature, args):
        f = _fn(builder, args[0], ir.VoidType(), [_I8P, _F64, _F64, _F64, _F64])
        builder.call(f, [_p(builder, args[1]), *args[2:]])
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def call_p_pddddd(typingctx, fn, p, a, b, c, d, e):
    """``void *f(void *p, cpVect (a, b), cpVect (c, d), double e)``; result as an int."""
    sig = types.int64(types.int64, types.int64, types.float64, types.float64, types.float64,
                      types.float64, types.float64)

    def codegen(context, builder, signature, args):
        f = _fn(builder, args[0], _I8P, [_I8P, _F64, _F64, _F64, _F64, _F64])
        r = builder.call(f, [_p(builder, args[1]), *args[2:]])
        return builder.ptrtoint(r, _I64)
    return sig, codegen


@intrinsic
def call_v_pii(typingctx, fn, p, a, b):
    """``void f(void *p, struct {uint64 a; uint64 b})`` (16-byte integer structure).

    Such a structure (e.g. ``cpShapeFilter``: group, then categories and mask packed in
    the second eight bytes) travels in two integer registers, like two int64 arguments.
    """
    sig = types.void(types.int64, types.int64, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        f = _fn(builder, args[0], ir.VoidType(), [_I8P, _I64, _I64])
        builder.call(f, [_p(builder, args[1]), args[2], args[3]])
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def load_i32(typingctx, addr):
    """The C ``int`` at an address."""
    sig = types.int32(types.int64)

    def codegen(context, builder, signature, args):
        ptr = builder.inttoptr(args[0], ir.IntType(32).as_pointer())
        return builder.load(ptr)
    return sig, codegen


@intrinsic
def store_i32(typingctx, addr, value):
    """Write a C ``int`` at an address."""
    sig = types.void(types.int64, types.int32)

    def codegen(context, builder, signature, args):
        ptr = builder.inttoptr(args[0], ir.IntType(32).as_pointer())
        builder.store(args[1], ptr)
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def load_i64(typingctx, addr):
    """The 64-bit integer (or pointer) at an address."""
    sig = types.int64(types.int64)

    def codegen(context, builder, signature, args):
        ptr = builder.inttoptr(args[0], _I64.as_pointer())
        return builder.load(ptr)
    return sig, codegen


@intrinsic
def voidptr(typingctx, addr):
    """An address as a ``void *`` (for ``numba.carray``)."""
    sig = types.voidptr(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)
    return sig, codegen
