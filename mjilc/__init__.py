"""mjilc: iterative learning control and learned friction feed-forward on MuJoCo robot joints.

Reproduces Norrlof & Gunnarsson, "An ILC approach to feed-forward friction compensation" (IFAC 2020), and extends
it. The contracts a plant, a controller, a feed-forward, an ILC update and a friction learner implement are in
`mjilc.core`; `mjilc.learn(approach, plant=..., reference=..., iterations=...)` is the iteration driver
(`mjilc.learning.driver`), `mjilc.Approach` composes a learner from parts (`mjilc.learning.approach`).

The folders are the roles (docs/architecture.md): `model/` what the robot is, `plants/` what produces the data,
`control/` the closed loop, `analysis/` its linear theory, `learning/` the learners, `io/` files in and out,
`servo/` the real joint, `experiments/` the studies, `cli.py` the program. The names below are imported on first
use (PEP 562), so `import mjilc` loads no numpy, scipy or MuJoCo; the former module paths (`mjilc.control.loop`,
`mjilc.control.batch`, ...) are aliases of the new ones (`mjilc._aliases`).
"""

from . import startup  # noqa: F401 -- first (docs/faults.md): the program's signal handling before the imports
from ._aliases import ALIASES as _ALIASES, install as _install
from ._lazy import exports as _exports

_install()

__version__ = "0.1.0"

_EXPORTS = {
    "AnalyticJoint": "plants.analytic", "MujocoJoint": "plants.mujoco",
    "Approach": "learning.approach", "FrictionLearner": "learning.approach",
    "AsymmetricCoulomb": "model.friction", "Coulomb": "model.friction", "LuGre": "model.friction",
    "PerJointFriction": "model.friction", "PlantFriction": "model.friction", "Stribeck": "model.friction",
    "ConfigError": "errors",
    "Controller": "core", "FeedForward": "core", "ILCUpdate": "core", "Plant": "core",
    "ControllerParams": "control.feedback", "PD": "control.feedback", "PID": "control.feedback",
    "InertiaFeedForward": "control.feedforward",
    "Episode": "control.episode", "run_episode": "control.loop",
    "ConventionalILC": "learning.ilc", "NormOptimalILC": "learning.ilc",
    "JointParams": "model.joint",
    "Learner": "learning.driver", "LearningResult": "learning.driver", "learn": "learning.driver",
    "Robot": "model.robot", "puma560": "model.robot", "single_joint": "model.robot", "two_link": "model.robot",
    # modules, by their former short names (docs and examples use them: mjilc.analysis.spectral_radius, ...)
    "analysis": "", "core": "",
}
#: former top-level modules that the namespace offers as attributes (`mjilc.learning.friction_model`, `mjilc.learning.ilc`, ...)
_MODULES = {name.rpartition(".")[2]: new for name, new in _ALIASES.items() if name.count(".") == 1}

__getattr__, __dir__ = _exports(__name__, _EXPORTS, aliases=_MODULES)

__all__ = [
    "AnalyticJoint", "Approach", "AsymmetricCoulomb", "ConfigError", "Coulomb", "Controller", "ControllerParams",
    "ConventionalILC", "Episode", "FeedForward", "FrictionLearner", "ILCUpdate", "InertiaFeedForward", "JointParams",
    "Learner", "LearningResult", "LuGre", "MujocoJoint", "NormOptimalILC", "PD", "PID", "PerJointFriction", "Plant",
    "PlantFriction", "Robot", "Stribeck", "analysis", "core", "friction", "ilc", "learn", "puma560", "reference",
    "run_episode", "single_joint", "two_link", "__version__",
]
