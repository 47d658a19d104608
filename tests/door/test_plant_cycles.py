"""Validation 7: 300 instantiate / step / free cycles in one process: no crash, no growing memory."""

import resource

import numpy as np


def _rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def test_300_instantiate_step_free_cycles(fmu2_unzipped, kit):
    rss = []
    for k in range(300):
        p = kit.Plant(fmu2_unzipped, {"substep": 1e-3}, instance=f"p{k}")
        p.set_array("tau", [0.0, -5.0, 0.0, 0.0, 0.0])
        for _ in range(5):
            p.step(1e-3)
        assert np.isfinite(p.get("energy"))
        p.free()
        if k in (49, 299):
            rss.append(_rss_mb())
    per_cycle_kb = (rss[1] - rss[0]) * 1024 / 250
    print(f"RSS after 50 cycles {rss[0]:.1f} MB, after 300 {rss[1]:.1f} MB ({per_cycle_kb:.1f} kB per cycle)")
    # pythonfmu's C wrapper keeps a re-executed copy of the (small) wrapper module per
    # instantiation, about 20 kB; a leaked plant (Pinocchio model + data + buffers) would be
    # about 180 kB per cycle.
    assert per_cycle_kb < 60.0
