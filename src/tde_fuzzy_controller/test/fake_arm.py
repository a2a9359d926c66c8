"""An arm model in closed form for the computed-torque tests (no simulator needed)."""

import numpy as np

#: The value of ``ctc.model`` that selects it (this folder is on sys.path under pytest).
FACTORY = 'fake_arm:FakeArm'

M = np.diag([1.0, 2.0, 3.0]) + 0.1


class FakeArm:
    """M(q) = diag(1, 2, 3) + 0.1 (coupled, constant), h(q, dq) = 5 q + dq."""

    closed = 0

    def __init__(self, config):
        self.config = config

    def mass_matrix(self, q):
        return M

    def bias_torque(self, q, dq):
        return 5.0 * np.asarray(q) + np.asarray(dq)

    def close(self):
        FakeArm.closed += 1
