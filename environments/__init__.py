"""Environments for rlgrade: gridworld MDPs, the pymunk crawler and Agg drawing.

This package knows nothing of grading. The classic support modules (``util``, ``mdp``,
``environment``, ``learningAgents``, ``game``, ``featureExtractors``) live in
:mod:`environments.classic` and are handed to agent code under their short names by
:func:`environments.classic.install`.
"""
