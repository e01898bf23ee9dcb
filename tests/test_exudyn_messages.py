"""Exudyn's "large amount of memory allocations" warning: moving contact points allocate by design
(new marker weights every step, see bridges.moving_contact.allocation_warning_off), so the
solvers switch that one check off for their solve and restore Exudyn's threshold afterwards."""
import exudyn.solver as exu_solver

from bridges import BridgeDefinition, Section, build_basis
from bridges.exudyn_solver import solve_exudyn
from bridges.load_trains import hslm_a
from bridges.moving_loads import MovingLoadCase

WARNING = "memory allocations"


def test_moving_load_solve_prints_no_allocation_warning(capfd):
    basis = build_basis(BridgeDefinition(spans=(12.0,), section=Section(shape="box", width=4.0, height=1.2)))
    train = hslm_a(1)
    case = MovingLoadCase(train.positions[:6], train.loads[:6], 200 / 3.6, tail=0.1)
    # a low threshold makes the check fire on this short run (~20 new vectors a step, measured);
    # Exudyn's own 10⁵ is reached by the default scenario's runs (123 000 and 188 000)
    old = exu_solver.solverCheckMemoryAllocationsThreshold
    exu_solver.solverCheckMemoryAllocationsThreshold = 100
    try:
        res = solve_exudyn(basis, case)
        assert exu_solver.solverCheckMemoryAllocationsThreshold == 100      # restored after the solve
    finally:
        exu_solver.solverCheckMemoryAllocationsThreshold = old
    out = capfd.readouterr()
    assert res.peak_acceleration > 0
    assert WARNING not in out.out and WARNING not in out.err
