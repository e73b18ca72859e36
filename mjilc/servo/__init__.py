"""A real joint: the Dynamixel XL330 servo of BAM's bench (docs/servo.md).

`logs` reads BAM's JSON logs, `model` holds BAM 1.0.2's XL330 model (parameters, firmware, friction budgets M1-M6,
parameter files), `bam` is BAM's discretisation vectorised over parameter sets x logs, `plants` the servo as a
plant on the bam, MuJoCo and scipy-reference engines, `replay` the `mjilc replay` command, `crosscheck` MuJoCo
against the reference, `identify` the `mjilc identify` command (least squares on the bam engine), `bench` its
timing row, `twin` the split of the servo into mjilc's controller and plant, `experiment` the servo's experiment
file for `mjilc run` (the paper's approaches on the identified servo through mjilc's loop)."""

from __future__ import annotations

from .._lazy import exports as _exports

_EXPORTS = {
    'BamServo': 'plants',
    'Bench': 'model',
    'LogBatch': 'bam',
    'MujocoServo': 'plants',
    'ReferenceServo': 'plants',
    'ServoLog': 'logs',
    'ServoParams': 'model',
    'at_temperature': 'model',
    'fit': 'identify',
    'load_logs': 'logs',
    'mae': 'bam',
    'make_plant': 'plants',
    'params_toml': 'model',
    'read_log': 'logs',
    'read_params': 'model',
    'replay': 'replay',
    'resample': 'logs',
    'rollout': 'bam',
    'simulate_log': 'plants',
}

__getattr__, __dir__ = _exports(__name__, _EXPORTS)

__all__ = ['BamServo', 'Bench', 'LogBatch', 'MujocoServo', 'ReferenceServo', 'ServoLog', 'ServoParams', 'at_temperature', 'fit', 'load_logs', 'mae', 'make_plant', 'params_toml', 'read_log', 'read_params', 'replay', 'resample', 'rollout', 'simulate_log']
