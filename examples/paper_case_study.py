"""The paper's case study in a few lines: the 2-link arm learns its four parameters.

The arm of Table 1 (bundled as ``planar_2link``) tracks the raised-cosine
trajectory of eq. (29) with the composite adaptive controller and the
fractional filter lam/(s^alpha + lam), starting from theta(0) = 0.

Run:  python examples/paper_case_study.py      (FRACPIN_EXAMPLE_DURATION=2 for a quick run)
"""

import os

import fracpin as fp
from fracpin.studies import paper
from fracpin.viz.figures import plot_parameters, save_figure

duration = float(os.environ.get("FRACPIN_EXAMPLE_DURATION", "10"))
out = os.environ.get("FRACPIN_EXAMPLE_OUT", "example_output")

robot = fp.load_robot("planar_2link")
controller = fp.CompositeAdaptiveController(
    robot,
    Lambda=paper.LAMBDA,
    KD=paper.KD,
    Gamma=paper.GAMMA,
    lam_f=paper.LAM_F,
    alpha=0.8,
    dt=2e-4,  # the paper's gains are stiff: 5 kHz
    gain="least_squares",
    parametrization=paper.paper_parametrization(robot),
    theta0=paper.THETA0,
)
trajectory = fp.trajectories.Cosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)
result = fp.simulate(robot, controller, trajectory, duration=duration, dt=2e-4, q0=paper.Q0)

print(f"after {result.duration:.1f} s   estimate       true")
for name, estimate, true in zip(paper.THETA_NAMES, result.theta[-1], paper.THETA_STAR, strict=True):
    print(f"  {name:8s}           {estimate:9.4f}  {true:9.4f}")
print("files:", *save_figure(plot_parameters(result, theta_true=paper.THETA_STAR), f"{out}/theta"))
