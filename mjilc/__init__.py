"""mjilc: iterative learning control and learned friction feed-forward on MuJoCo robot joints.

Reproduces Norrlof & Gunnarsson, "An ILC approach to feed-forward friction compensation" (IFAC 2020), and extends
it. The contracts a plant, a controller, a feed-forward, an ILC update and a friction learner implement are in
`mjilc.core`; `mjilc.learn(approach, plant=..., reference=..., iterations=...)` is the iteration driver
(`mjilc.driver`), `mjilc.Approach` composes a learner from parts (`mjilc.approach`).
"""

from . import startup  # noqa: F401 -- first (docs/faults.md): the program's signal handling before the imports
from . import analysis, core, friction, ilc, reference
from .approach import Approach, FrictionLearner
from .controllers import PD, PID, InertiaFeedForward
from .core import Controller, FeedForward, ILCUpdate, Plant
from .driver import Learner, LearningResult, learn
from .errors import ConfigError
from .ilc import ConventionalILC, NormOptimalILC
from .loop import Episode, run_episode
from .params import ControllerParams, JointParams
from .model.friction import AsymmetricCoulomb, Coulomb, LuGre, PerJointFriction, PlantFriction, Stribeck
from .plants import AnalyticJoint, MujocoJoint
from .robots import Robot, puma560, single_joint, two_link

__version__ = "0.1.0"

__all__ = [
    "AnalyticJoint", "Approach", "AsymmetricCoulomb", "ConfigError", "Coulomb", "Controller", "ControllerParams", "ConventionalILC", "Episode",
    "FeedForward", "FrictionLearner", "ILCUpdate", "InertiaFeedForward", "JointParams", "Learner", "LearningResult",
    "LuGre", "MujocoJoint", "NormOptimalILC", "PD", "PID", "PerJointFriction", "Plant", "PlantFriction", "Robot",
    "Stribeck", "analysis", "core", "friction", "ilc", "learn", "puma560", "reference", "run_episode",
    "single_joint", "two_link", "__version__",
]
