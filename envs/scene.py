"""Scene queries every MuJoCo task env uses: free-body poses, contacts, rest."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

REST_LIN_VEL = 0.03  # m/s: an object moving slower than this is at rest
REST_ANG_VEL = 0.5  # rad/s
TABLE_GEOM = "table"  # the work surface's geom name, in every scene


class SceneQueries:
    """Mixin over ``self.model``/``self.data``: poses of free and mocap bodies, contacts, rest."""

    def _free_adr(self, body: str) -> tuple[int, int]:
        jnt = self.model.body(body).jntadr[0]
        return int(self.model.jnt_qposadr[jnt]), int(self.model.jnt_dofadr[jnt])

    def set_body_pose(
        self, body: str, pos: np.ndarray, yaw: float = 0.0, rot: Rotation | None = None
    ) -> None:
        """Place a free body at ``pos`` with orientation ``rot`` (default: ``yaw`` about z)."""
        qa, va = self._free_adr(body)
        rot = rot if rot is not None else Rotation.from_euler("z", yaw)
        x, y, z, w = rot.as_quat()
        self.data.qpos[qa : qa + 3] = pos
        self.data.qpos[qa + 3 : qa + 7] = [w, x, y, z]
        self.data.qvel[va : va + 6] = 0.0

    def set_mocap_pose(self, body: str, pos: np.ndarray, yaw: float = 0.0) -> None:
        """Place a mocap (held in place) body at ``pos`` with ``yaw`` about z."""
        mocap = self.model.body(body).mocapid[0]
        self.data.mocap_pos[mocap] = pos
        self.data.mocap_quat[mocap] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]

    def body_pos(self, body: str) -> np.ndarray:
        return self.data.xpos[self.model.body(body).id].copy()

    def body_rot(self, body: str) -> Rotation:
        return Rotation.from_matrix(self.data.xmat[self.model.body(body).id].reshape(3, 3))

    def body_yaw(self, body: str) -> float:
        m = self.data.xmat[self.model.body(body).id].reshape(3, 3)
        return float(np.arctan2(m[1, 0], m[0, 0]))

    def body_frame_offset(self, body: str, point: np.ndarray) -> np.ndarray:
        """``point`` (world) in the body's frame."""
        bid = self.model.body(body).id
        return self.data.xmat[bid].reshape(3, 3).T @ (point - self.data.xpos[bid])

    def at_rest(self, body: str) -> bool:
        _, va = self._free_adr(body)
        v = self.data.qvel[va : va + 6]
        return bool(np.linalg.norm(v[:3]) < REST_LIN_VEL and np.linalg.norm(v[3:]) < REST_ANG_VEL)

    def geoms_of(self, body: str) -> set[int]:
        cache = self.__dict__.setdefault("_body_geoms", {})
        if body not in cache:
            bid = self.model.body(body).id
            cache[body] = set(np.flatnonzero(self.model.geom_bodyid == bid).tolist())
        return cache[body]

    def contacting(self, geoms_a: set[int], geoms_b: set[int]) -> bool:
        # The contact list's field arrays, not its MjContact items: each item costs a wrapper
        # (about 14 us), the arrays under one.
        contacts = self.data.contact
        for g1, g2 in zip(contacts.geom1.tolist(), contacts.geom2.tolist(), strict=True):
            if (g1 in geoms_a and g2 in geoms_b) or (g2 in geoms_a and g1 in geoms_b):
                return True
        return False

    def touching(self, body_a: str, body_b: str) -> bool:
        return self.contacting(self.geoms_of(body_a), self.geoms_of(body_b))

    def on_table(self, body: str) -> bool:
        """``body`` touches the work surface (the geom named ``TABLE_GEOM``)."""
        return self.contacting(self.geoms_of(body), {self.model.geom(TABLE_GEOM).id})
