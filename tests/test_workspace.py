"""A skill's workspace: computed with the trial's planner on a coarse grid (one session-wide run of
``binomap workspace``), sampled and measured over its reachable cells, cached by the primitive's
hash, and the command's refusals."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from binomap_core.errors import BinomapError, InputError
from binomap_core.io import save_model
from binomap_core.models import BimanualPrimitive
from binomap_core.models.outcome import Outcome
from binomap_core.runtime.benchmark.record import primitive_sha256
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.workspace import (
    Workspace,
    WorkspaceCell,
    WorkspaceGrid,
    load_workspace,
    workspace_for,
    workspace_path,
)
from binomap_core.runtime.workspace import compute as compute_module
from binomap_core.runtime.workspace.model import EnvironmentRecord
from binomap_core.scenes.region import PlacementRegion, TrialPlacement
from tests.test_bench_support import fixture_primitive

PAIR = "pivoting-bowl"
COARSE = "30,0,30"
"""x at -30, 0 and +30 cm, y at 0: three cells, the far ones past what the arms reach well."""
REFUSALS = {Outcome.UNREACHABLE, Outcome.UNSAFE_PLAN, Outcome.INTER_ARM_GAP, Outcome.TIMING_FAILED}


@pytest.fixture(scope="session")
def designed() -> BimanualPrimitive:
    """The bowl's nominal motion at the origin, with o_base (no learning)."""
    return fixture_primitive(PAIR)


@pytest.fixture(scope="session")
def computed(designed: BimanualPrimitive, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One ``binomap workspace`` run of the designed primitive on the coarse grid."""
    tmp = tmp_path_factory.mktemp("workspace")
    files = {"primitive": tmp / "primitive.json", "out": tmp / "ws.json", "plot": tmp / "ws.png"}
    save_model(designed, files["primitive"])
    args = ["--primitive", str(files["primitive"]), "--grid", COARSE]
    outputs = ["--out", str(files["out"]), "--plot", str(files["plot"])]
    assert main(["workspace", "--skill", "pivoting", "--object", "bowl", *args, *outputs]) == 0
    return files


def _workspace(reachable: list[bool], grid: WorkspaceGrid) -> Workspace:
    """A workspace on ``grid`` with the given cells reachable (the others unreachable)."""
    cells = [
        WorkspaceCell(
            x_m=p.x,
            y_m=p.y,
            yaw_rad=p.yaw,
            outcome=Outcome.SUCCESS if ok else Outcome.UNREACHABLE,
            reason="" if ok else "unreachable (left arm)",
        )
        for p, ok in zip(grid.placements(), reachable, strict=True)
    ]
    return Workspace(
        pair=PAIR,
        robot="dual_panda",
        primitive_sha256="0" * 64,
        grid=grid,
        cells=cells,
        seconds_per_cell=0.0,
        environment=EnvironmentRecord(python="3", machine="m", cpu="c", packages={}),
    )


def test_the_command_writes_the_workspace_of_the_primitive_and_its_plot(
    computed: dict[str, Path], designed: BimanualPrimitive, capsys: pytest.CaptureFixture[str]
) -> None:
    ws = load_workspace(computed["out"])
    assert (ws.kind, ws.pair, ws.robot) == ("workspace", PAIR, "dual_panda")
    assert ws.primitive_sha256 == primitive_sha256(designed)
    assert [round(c.x_m, 6) for c in ws.cells] == [-0.3, 0.0, 0.3] and ws.grid.shape == (3, 1, 1)
    assert ws.cells[1].reachable  # the motion where it was designed
    refused = [c for c in ws.cells if not c.reachable]
    assert refused and all(c.outcome in REFUSALS and c.reason for c in refused)
    assert ws.environment.packages["pybullet"] and ws.seconds_per_cell > 0.0
    assert computed["plot"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["validate", str(computed["out"])]) == 0 and "valid workspace" in capsys.readouterr().out


def test_samples_stay_in_reachable_cells_inside_the_region() -> None:
    grid = WorkspaceGrid(half_x_m=0.06, half_y_m=0.06, step_m=0.06)
    ws = _workspace([True, False, True, False, True, False, True, False, False], grid)
    within = PlacementRegion.centred(0.05, 0.08, 0.2)
    draws = [ws.sample(seed, within) for seed in range(300)]
    assert all(ws.contains(p) and within.contains(p) for p in draws)
    assert ws.sample(4, within) == ws.sample(4, within) and ws.sample(4, within) != ws.sample(5, within)
    # Inside `within` the cells at x = +-6 cm keep 2 of their 6 cm, those at y = +-6 cm 5 of 6: the
    # reachable parts measure 2x5, 2x5, 6x6 (the centre) and 2x5 [cm^2] of the 10x16 on the grid.
    in_centre = np.mean([abs(p.x) < 0.03 and abs(p.y) < 0.03 for p in draws])
    assert 36 / 66 - 0.1 < in_centre < 36 / 66 + 0.1
    assert np.ptp([p.yaw for p in draws]) > 0.3  # a grid without yaws holds every yaw of `within`
    assert ws.reachable_fraction() == pytest.approx(4 / 9)
    assert ws.reachable_fraction(within) == pytest.approx(66 / 160)
    unreachable_corner = PlacementRegion(x_min_m=0.07, x_max_m=0.09, y_min_m=0.07, y_max_m=0.09)
    with pytest.raises(BinomapError, match="no reachable placement"):
        ws.sample(0, unreachable_corner)


def test_a_grid_with_yaws_samples_the_yaw_cells_it_reached() -> None:
    grid = WorkspaceGrid(
        half_x_m=0.03, half_y_m=0.03, step_m=0.03, half_yaw_rad=math.radians(30.0), yaw_steps=3
    )
    ws = _workspace([i % 3 == 2 for i in range(27)], grid)  # only the +30 deg cells
    draws = [ws.sample(seed) for seed in range(100)]
    assert all(math.radians(15.0) <= p.yaw <= math.radians(45.0) for p in draws)
    assert not ws.contains(TrialPlacement(0.0, 0.0, 0.0)) and ws.contains(TrialPlacement(0.0, 0.0, 0.6))
    assert ws.reachable_fraction(PlacementRegion.centred(0.03, 0.03, 0.0)) == 0.0


def test_a_file_whose_cells_are_off_the_grid_is_refused(tmp_path: Path) -> None:
    grid = WorkspaceGrid(half_x_m=0.03, half_y_m=0.0, step_m=0.03)
    data = _workspace([True, True, False], grid).model_dump(mode="json")
    data["cells"] = data["cells"][:2]
    path = tmp_path / "ws.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match="3 points but there are 2 cells"):
        load_workspace(path)


def test_the_cache_is_reused_for_the_same_primitive_and_recomputed_for_a_changed_one(
    computed: dict[str, Path], designed: BimanualPrimitive, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cached = load_workspace(computed["out"])
    path = workspace_path(tmp_path, PAIR, "dual_panda")
    shutil.copy(computed["out"], path)
    calls: list[str] = []

    def compute(primitive: BimanualPrimitive, *args: object, **kwargs: object) -> Workspace:
        calls.append(primitive_sha256(primitive))
        return cached.model_copy(update={"primitive_sha256": calls[-1]})

    monkeypatch.setattr(compute_module, "compute_workspace", compute)
    assert workspace_for(designed, PAIR, "dual_panda", tmp_path, cached.grid) == cached and not calls
    moved = designed.left.with_positions(designed.left.positions + np.array([0.0, 0.0, 0.001]))
    changed = designed.model_copy(update={"left": moved})
    assert primitive_sha256(changed) != cached.primitive_sha256
    again = workspace_for(changed, PAIR, "dual_panda", tmp_path, cached.grid)
    assert calls == [primitive_sha256(changed)] and again.primitive_sha256 == calls[0]
    assert load_workspace(path).primitive_sha256 == calls[0]
    workspace_for(changed, PAIR, "dual_panda", tmp_path, cached.grid)
    assert len(calls) == 1


@pytest.mark.parametrize(
    "args, message",
    [
        (["--skill", "juggling", "--object", "bowl"], "juggling-bowl"),
        (["--skill", "pivoting", "--object", "anvil"], "pivoting-anvil"),
        (["--skill", "pivoting", "--object", "bowl", "--robot", "r2d2"], "r2d2"),
        (["--skill", "pivoting", "--object", "bowl", "--grid", "12,12"], "--grid"),
        (["--skill", "pivoting", "--object", "bowl", "--grid", "12,12,5"], "whole number of steps"),
        (["--skill", "wrapping", "--object", "ball"], "not 'wrapping'"),
    ],
)
def test_the_command_refuses_bad_input_with_one_line_and_exit_2(
    computed: dict[str, Path], args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["workspace", *args, "--primitive", str(computed["primitive"])]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_the_command_refuses_to_overwrite_without_force(
    computed: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["--skill", "pivoting", "--object", "bowl", "--primitive", str(computed["primitive"])]
    assert main(["workspace", *args, "--plot", str(computed["plot"])]) == 2
    assert str(computed["plot"]) in capsys.readouterr().err


def test_a_turned_twin_of_a_symmetric_body_moves_the_motion_as_the_body_itself() -> None:
    """The box looks the same turned by pi: a base placement recorded as its turned twin (the body
    origin on the far side of its middle) moves the motion to a trial's placement as the untwisted
    pose does, instead of turning it by pi and swapping the arms."""
    box = fixture_primitive("pivoting-box")
    assert box.base_cloud is not None
    middle = compute_module.footprint(box.base_cloud).centre_xy
    own = compute_module.nearest_equivalent_base(box, 0.2)
    assert own == compute_module.base_placement(box)  # nothing to turn: the same placement
    twin_at = {"x": 2 * middle[0] - own.x, "y": 2 * middle[1] - own.y, "yaw": own.yaw + math.pi}
    settings = {**box.provenance.stage_settings, "base_placement": twin_at}
    twin = box.model_copy(
        update={"provenance": box.provenance.model_copy(update={"stage_settings": settings})}
    )
    back = compute_module.nearest_equivalent_base(twin, 0.2)
    assert (back.x, back.y, back.yaw) == pytest.approx((own.x, own.y, own.yaw), abs=1e-9)
    trial = TrialPlacement(0.04, -0.03, 0.3)
    moved, moved_twin = compute_module.placed_motion(box, trial), compute_module.placed_motion(twin, trial)
    for arm in ("left", "right"):
        np.testing.assert_allclose(
            getattr(moved_twin, arm).positions, getattr(moved, arm).positions, atol=1e-9
        )
