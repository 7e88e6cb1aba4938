"""Episode animations: frame selection, frame contents, and the MP4/GIF files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("imageio")

from typer.testing import CliRunner

from hinav.cli import app
from hinav.scenario.spec import Scenario, load_scenario
from hinav.sim.episode import EpisodeResult, run_episode
from hinav.viz.animate import (
    FrameState,
    Renderer,
    animate_episode,
    frame_rows,
    frame_states,
)
from hinav.viz.bag import replay_scans

SMALL = Path(__file__).parents[1] / "ros2" / "small.yaml"


@pytest.fixture(scope="module")
def small() -> tuple[Scenario, EpisodeResult]:
    """One traced episode of the small scene, drawn by several tests (read only)."""
    scn = load_scenario(SMALL)
    return scn, run_episode(scn, trace=True)


def test_frame_rows_sample_sim_time_at_fps() -> None:
    t = np.arange(0, 10.05, 0.1)  # 101 cycles of 0.1 s
    rows = frame_rows(t, 0.1, 5.0)
    assert rows[:3] == [0, 2, 4] and rows[-1] == 100
    assert len(frame_rows(t, 0.1, 100.0)) == 101  # never more than one frame per cycle
    with pytest.raises(ValueError):
        frame_rows(t, 0.1, 0.0)


def test_frames_show_the_avoidance_and_the_prediction(
    small: tuple[Scenario, EpisodeResult],
) -> None:
    scn, result = small
    assert result.trace is not None
    scans, _ = replay_scans(scn, result.log.columns, result.seed)
    rows = list(range(len(result.log)))
    states = frame_states(result.log.columns, result.trace, scans, result.local_paths, rows)
    avoiding = [s for s in states if s.mode == "avoidance"]
    assert avoiding, "the box on the path must trigger avoidance"
    s = avoiding[len(avoiding) // 2]
    assert s.local_path is not None and s.subgoal is not None and s.candidates is not None
    assert s.prediction is not None and s.prediction.shape[1] == 3
    assert s.horizon is not None and s.horizon >= 1
    assert all(st.local_path is None for st in states if st.mode == "nominal")
    renderer = Renderer(scn, global_path=result.global_path, dpi=50)
    busy = renderer.draw(s)
    empty = renderer.draw(FrameState(t=s.t, pose=s.pose))
    renderer.close()
    h, w = renderer.shape
    assert busy.shape == (h, w, 3) and h % 16 == 0 and w % 16 == 0
    # the local path (green) is drawn only when there is one
    green = np.array([44, 160, 44])

    def count(img: np.ndarray) -> int:
        return int(np.sum(np.all(np.abs(img.astype(int) - green) < 30, axis=-1)))

    assert count(busy) > count(empty) + 20


@pytest.mark.parametrize("fmt", ["mp4", "gif"])
def test_animation_file(tmp_path: Path, fmt: str, small: tuple[Scenario, EpisodeResult]) -> None:
    import imageio.v3 as iio

    scn, result = small
    assert result.trace is not None
    out = animate_episode(
        tmp_path, scn, result.log.columns, trace=result.trace, global_path=result.global_path,
        local_paths=result.local_paths, fps=2.0, fmt=fmt,
    )  # fmt: skip
    assert out == tmp_path / f"episode.{fmt}" and out.stat().st_size > 1000
    frames = iio.imread(out, index=None)
    expected = len(frame_rows(result.log["t"], 0.1, 2.0))
    assert abs(len(frames) - expected) <= 1


def test_cli_animate_implies_trace(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        app,
        ["run", str(SMALL), "--out", str(tmp_path), "--animate", "--fps", "2", "--no-plot",
         "--quiet"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert (tmp_path / "episode.mp4").is_file()
    assert (tmp_path / "trace.json").is_file()
