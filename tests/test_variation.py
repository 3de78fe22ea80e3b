"""The manipulation envs' documented initial-state ranges hold, and seeds vary the layout."""

import gymnasium as gym
import numpy as np

import crossformer_bench  # noqa: F401
from crossformer_bench.envs.aloha import cut_sushi, uncap
from crossformer_bench.envs.franka import flip_pot

SEEDS = range(30)
POS_TOL = 0.01  # m: settling may nudge a free object
YAW_TOL = 0.03  # rad


def _wrap(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)


def _layouts(env_id: str, read) -> list[np.ndarray]:
    env = gym.make(env_id, image_size=16)
    out = []
    for seed in SEEDS:
        env.reset(seed=seed)
        out.append(np.asarray(read(env.unwrapped), dtype=float))
    env.close()
    return out


def _in_box(xy, low, high, tol=POS_TOL) -> bool:
    return bool(np.all(xy >= np.asarray(low) - tol) and np.all(xy <= np.asarray(high) + tol))


def _assert_varied(layouts: list[np.ndarray]) -> None:
    assert len({tuple(np.round(lay, 4)) for lay in layouts}) == len(layouts)


def _uncap(u) -> list[float]:
    return [*u.body_pos("pen")[:2], u.body_yaw("pen")]


def test_uncap_ranges():
    layouts = _layouts("CrossFormer/ALOHA-Uncap-v0", _uncap)
    for x, y, yaw in layouts:
        assert _in_box(np.array([x, y]), uncap.PEN_LOW, uncap.PEN_HIGH)
        assert uncap.PEN_YAW[0] - YAW_TOL <= yaw <= uncap.PEN_YAW[1] + YAW_TOL
    xs = np.array([lay[0] for lay in layouts])
    assert np.ptp(xs) > 0.1  # the draws spread over the documented box
    _assert_varied(layouts)


def _mocap_pose(u, body: str) -> tuple[np.ndarray, float]:
    m = u.model.body(body).mocapid[0]
    w, _, _, z = u.data.mocap_quat[m]
    return u.data.mocap_pos[m][:2].copy(), 2 * float(np.arctan2(z, w))


def _cut_sushi(u) -> list[float]:
    board, board_yaw = _mocap_pose(u, "board")
    block, block_yaw = _mocap_pose(u, "knife_block")
    centre = (u.body_pos("sushi_a") + u.body_pos("sushi_b"))[:2] / 2
    c, s = np.cos(board_yaw), np.sin(board_yaw)
    offset = np.array([[c, s], [-s, c]]) @ (centre - board)
    sushi_yaw = _wrap(u.body_yaw("sushi_a") - board_yaw)
    return [*board, board_yaw, *block, block_yaw, *offset, sushi_yaw]


def test_cut_sushi_ranges():
    layouts = _layouts("CrossFormer/ALOHA-CutSushi-v0", _cut_sushi)
    cs = cut_sushi
    for lay in layouts:
        board, board_yaw, block, block_yaw = lay[0:2], lay[2], lay[3:5], lay[5]
        offset, sushi_yaw = lay[6:8], lay[8]
        assert _in_box(board, cs.BOARD_LOW, cs.BOARD_HIGH, tol=1e-6)
        assert cs.BOARD_YAW[0] - 1e-6 <= board_yaw <= cs.BOARD_YAW[1] + 1e-6
        assert _in_box(block, cs.BLOCK_LOW, cs.BLOCK_HIGH, tol=1e-6)
        assert cs.BLOCK_YAW[0] - 1e-6 <= block_yaw <= cs.BLOCK_YAW[1] + 1e-6
        assert np.linalg.norm(board - block) >= cs.BOARD_BLOCK_GAP - 1e-6
        assert _in_box(offset, -cs.SUSHI_ON_BOARD, cs.SUSHI_ON_BOARD)
        assert cs.SUSHI_YAW[0] - YAW_TOL <= sushi_yaw <= cs.SUSHI_YAW[1] + YAW_TOL
    _assert_varied(layouts)


def _flip_pot(u) -> list[float]:
    x, y = u.body_pos("pot")[:2]
    axis = u.pot_axis()
    turn = _wrap(np.arctan2(axis[1], axis[0]) - np.arctan2(y, x))
    return [x, y, turn, float(u.variant == "opening facing left")]


def test_flip_pot_ranges():
    layouts = _layouts("CrossFormer/Franka-FlipPot-v0", _flip_pot)
    lo, hi = np.deg2rad(flip_pot.OPENING_TURN_DEG)
    for x, y, turn, left in layouts:
        assert _in_box(np.array([x, y]), flip_pot.POT_LOW, flip_pot.POT_HIGH)
        reach = np.hypot(x, y)
        assert flip_pot.POT_REACH[0] - POS_TOL <= reach <= flip_pot.POT_REACH[1] + POS_TOL
        assert lo - YAW_TOL <= abs(turn) <= hi + YAW_TOL
        assert (turn > 0) == bool(left)  # the variant names the side the opening faces
    assert {lay[3] for lay in layouts} == {0.0, 1.0}
    _assert_varied(layouts)
