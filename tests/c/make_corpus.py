"""Write the fuzzer's seed corpus (tests/c/corpus), the inputs of tests/c/fuzz_fmu.c.

    python tests/c/make_corpus.py

The seeds are model independent: a state or data seed in patch mode edits the valid image the
harness makes from whatever FMU it runs (offsets in the fixed header part), a call seed names
value references by their position in the table (1 is internal_step_s).  The fuzzer's finds are
not added here (they are fixed, and their regressions live in tests/c/regress_fmu.c).
"""
from __future__ import annotations

import math
import struct
from pathlib import Path

OUT = Path(__file__).resolve().parent / "corpus"
STATE, CALLS, DATA = 0, 1, 2
V3, RESEAL, PATCH = 4, 8, 16


def d(x: float) -> bytes:
    """A raw double argument (selector >= 200, then its 8 bytes)."""
    return bytes([255]) + struct.pack("<d", x)


def edit(offset: int, data: bytes) -> bytes:
    return struct.pack("<HB", offset, len(data)) + data


# VM ops of call_target: op, slot, vr, then the op's arguments
def op(code: int, slot: int = 0, vr: int = 0, *args: bytes) -> bytes:
    return bytes([code, slot, vr]) + b"".join(args)


INIT, ENTER, EXIT, STEP, SET, GET, GETS, SETS, FREES, SER, DES, MUT, RESET, TERM, NEW, DD, TIME, SETUP, BATCH, COPY = \
    range(20)
H01 = bytes([0])           # step_size: 0.01 s
NOW = bytes([0])           # the FMU's time as the communication point


def step(h: bytes = H01) -> bytes:
    return op(STEP, 0, 0, h, NOW)


SEEDS = {
    # serialised states (patch mode over the harness's own valid state)
    "state_valid_v2": bytes([STATE | RESEAL | PATCH]),
    "state_valid_v3": bytes([STATE | V3 | RESEAL | PATCH]),
    "state_mode_nan_v2": bytes([STATE | RESEAL | PATCH]) + edit(48, struct.pack("<d", math.nan)),
    "state_time_huge_v3": bytes([STATE | V3 | RESEAL | PATCH]) + edit(32, struct.pack("<d", 1e300)),
    "state_step_tiny_v2": bytes([STATE | RESEAL | PATCH]) + edit(56, struct.pack("<d", 1e-300)),
    "state_engine_header_v3": bytes([STATE | V3 | RESEAL | PATCH]) + edit(176, b"\xff" * 8),
    "state_unsealed_v2": bytes([STATE | PATCH]) + edit(40, b"\x01"),
    "state_garbage_v3": bytes([STATE | V3 | RESEAL]) + b"FBFMUST\0\x02\0\0\0" + bytes(range(40)),
    "state_truncated_v2": bytes([STATE]) + b"FBFMUST\0\x02\0\0\0",
    # call sequences
    "calls_steps_v2": bytes([CALLS]) + op(INIT) + step() * 5 + op(GET, 0, 20) + op(TERM),
    "calls_double_free_v3": bytes([CALLS | V3]) + op(INIT) + op(GETS, 0) + op(COPY, 0) + op(FREES, 0) + op(FREES, 1)
    + op(GETS, 2) + op(GETS, 3) + op(SETS, 1) + step(),
    "calls_serialise_v2": bytes([CALLS]) + op(INIT) + step() + op(GETS, 0) + op(SER, 0) + op(MUT, 0, 0, b"\x30\x00\x7f")
    + op(DES, 1) + op(SER, 0) + op(DES, 1) + op(SETS, 1) + step(),
    "calls_error_state_v3": bytes([CALLS | V3]) + op(INIT) + step() + op(SET, 0, 1, bytes([4])) + op(GETS, 0)
    + op(SER, 0) + op(DES, 1) + op(SETS, 1) + op(RESET) + op(INIT) + step(),
    "calls_reset_cycle_v2": bytes([CALLS]) + op(INIT) + step() + op(RESET) + op(INIT) + step() + op(TERM) + op(RESET)
    + op(ENTER) + op(EXIT),
    "calls_long_steps_v3": bytes([CALLS | V3]) + op(INIT) + op(STEP, 0, 0, d(3e7), NOW) + op(STEP, 0, 0, d(math.nan), NOW)
    + op(STEP, 0, 0, d(-1.0), NOW) + op(STEP, 0, 0, d(1e300), bytes([250]) + d(1e300)) + step(),
    "calls_inputs_v2": bytes([CALLS]) + op(SET, 0, 7, bytes([16])) + op(INIT) + op(RESET) + op(SET, 0, 7, bytes([3]))
    + op(INIT) + step() + op(BATCH, 0, 0, *(bytes([v, 16]) for v in (6, 7, 8, 9))) + step(),
    "calls_setup_v2": bytes([CALLS]) + op(SETUP, 0, 0, d(1e300), d(-1e300), bytes([1]), d(0.0)) + op(ENTER) + op(EXIT),
    "calls_new_instance_v3": bytes([CALLS | V3]) + op(INIT) + op(GETS, 0) + op(GETS, 1) + op(NEW) + op(SETS, 0)
    + op(FREES, 1) + op(INIT) + op(GETS, 2),
    "calls_directional_v2": bytes([CALLS]) + op(INIT) + op(DD, 0, 20, bytes([6, 2])) + step(),
    "calls_get_instantiated_v3": bytes([CALLS | V3]) + op(GET, 0, 20) + op(GET, 0, 0) + op(TIME) + op(INIT),
    # model data images (patch mode over the FMU's own)
    "data_valid_v2": bytes([DATA | RESEAL | PATCH]),
    "data_valid_v3": bytes([DATA | V3 | RESEAL | PATCH]),
    "data_count_v2": bytes([DATA | RESEAL | PATCH]) + edit(12, b"\xff\xff\xff\x7f"),
    "data_first_shape_v3": bytes([DATA | V3 | RESEAL | PATCH]) + edit(24, b"\xff" * 8),
    "data_unsealed_v3": bytes([DATA | V3 | PATCH]) + edit(100, b"\x00"),
    "data_garbage_v2": bytes([DATA | RESEAL]) + b"FBMODEL\0\x02\0\0\0\x03\0\0\0" + bytes(range(64)) + bytes(8),
}


def main():
    OUT.mkdir(exist_ok=True)
    for old in OUT.iterdir():
        old.unlink()
    for name, data in SEEDS.items():
        (OUT / name).write_bytes(data)
    print(f"{OUT}: {len(SEEDS)} seeds, {sum(map(len, SEEDS.values()))} bytes")  # noqa: T201


if __name__ == "__main__":
    main()
