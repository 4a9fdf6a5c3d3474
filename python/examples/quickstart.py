import numpy as np
import stmpc

# the thesis's grid generator (section 3.3): ẋ = (ω, −(D/M)ω + u/M), ZOH at T_s = 0.2 s
M, d = 1000 / (2 * np.pi * 60), -np.log(0.997) / 0.2
X = stmpc.Polytope.from_box([-200, -60], [200, 60])
U, D = stmpc.Polytope.from_box([-6], [6]), stmpc.Polytope.from_box([-0.05, -0.06], [0.05, 0.06])
sys = stmpc.System.from_continuous([[0, 1], [0, -d]], [[0], [1 / M]], 0.2, X, U, D)
design = stmpc.design(sys, Q=np.eye(2), R=np.eye(1), N=219, terminal="mrpi",
                      require=stmpc.Polytope.from_box([-200, -0.8], [200, 0.8]))
print(design, stmpc.certify(design).certified)  # N = 198 sets, certified
print(design.controller.step([150.0, 0.0]))     # (88, array([-6.]), 'qp')
