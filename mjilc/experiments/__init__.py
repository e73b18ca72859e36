"""Experiments built on the library: the cross-check, the paper protocol, and studies beyond it."""


__all__ = []
