"""Stand-in nominal models shared by the controller tests."""

import numpy as np


class IdentityModel:
    """f = 0 and g = I on ``joints`` joints, so a law's output is its own arithmetic; with
    ``says_count=False`` it has no ``n_joints`` (the per-joint arguments must give it)."""

    def __init__(self, joints=2, says_count=True):
        self._joints = joints
        if says_count:
            self.n_joints = joints

    def f(self, q, qd):
        return np.zeros(self._joints)

    def g(self, q):
        return np.eye(self._joints)
