"""A real joint: the Dynamixel XL330 servo of BAM's bench (docs/servo.md).

`logs` reads BAM's JSON logs, `model` holds BAM 1.0.2's XL330 model (parameters, firmware, friction budgets M1-M6,
parameter files), `bam` is BAM's discretisation vectorised over parameter sets x logs, `plants` the servo as a
plant on the bam, MuJoCo and scipy-reference engines, `replay` the `mjilc replay` command, `crosscheck` MuJoCo
against the reference, `identify` the `mjilc identify` command (least squares on the bam engine), `bench` its
timing row, `twin` the split of the servo into mjilc's controller and plant, `experiment` the servo's experiment
file for `mjilc run` (the paper's approaches on the identified servo through mjilc's loop).
"""

from .bam import LogBatch, mae, rollout
from .logs import ServoLog, load_logs, read_log, resample
from .identify import fit
from .model import Bench, ServoParams, at_temperature, params_toml, read_params
from .plants import BamServo, MujocoServo, ReferenceServo, make_plant, simulate_log
from .replay import replay

__all__ = ["BamServo", "Bench", "LogBatch", "MujocoServo", "ReferenceServo", "ServoLog", "ServoParams",
           "at_temperature", "fit", "load_logs", "mae", "make_plant", "params_toml", "read_log", "read_params", "replay", "resample", "rollout",
           "simulate_log"]
