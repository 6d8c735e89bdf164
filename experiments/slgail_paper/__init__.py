"""The SL-GAIL paper's experiment (Hu et al., Biomimetics 2024), built on sb3_slgail and phantom_omni.

The evaluation protocol and its metrics (:mod:`slgail_paper.evaluation`), agent specs
(:mod:`slgail_paper.agents`), the paper's numbers and tables (:mod:`slgail_paper.paper`,
:mod:`slgail_paper.tables`), figures (:mod:`slgail_paper.plots`), Rerun replays
(:mod:`slgail_paper.replay`) and the reproduction pipeline (:mod:`slgail_paper.reproduce`).
Nothing in ``sb3_slgail`` or ``phantom_omni`` imports this package.
"""
