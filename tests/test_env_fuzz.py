"""Hypothesis drives the env with arbitrary actions and valid settings: never NaN/inf, never an unexplained crash."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from phantom_omni import PhantomOmniTrackingEnv
from phantom_omni.references import REFERENCES
from phantom_omni.rewards import REWARD_FUNCTIONS

settings_kwargs = dict(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

valid_settings = st.fixed_dictionaries({
    "reference": st.sampled_from(sorted(REFERENCES)),
    "dt": st.floats(1e-3, 0.05),
    "substeps": st.integers(1, 4),
    "torque_limit": st.floats(0.01, 50.0),
    "reward": st.sampled_from(sorted(REWARD_FUNCTIONS)),
    "reward_sensitivity": st.floats(0.01, 10.0),
    "reward_threshold": st.floats(1e-3, 1.0),
    "disturbance_probability": st.floats(0.0, 1.0),
    "disturbance_scale": st.floats(0.0, 50.0),
})
reset_options = st.fixed_dictionaries({}, optional={
    "initial_noise": st.floats(0.0, 1.0),
    "start_near_reference": st.booleans(),
    "reference_time": st.floats(-1e3, 1e3),
    "disturbance_probability": st.floats(0.0, 1.0),
})
any_floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
actions = st.one_of(
    arrays(np.float64, 3, elements=any_floats),
    arrays(np.float32, 3, elements=st.floats(-1e6, 1e6, width=32)),
    arrays(np.float64, st.integers(0, 5), elements=any_floats),
)


@settings(**settings_kwargs)
@given(kwargs=valid_settings, options=reset_options, seed=st.integers(0, 2**31 - 1),
       action_list=st.lists(actions, min_size=1, max_size=60))
def test_env_never_emits_non_finite_values(kwargs, options, seed, action_list):
    env = PhantomOmniTrackingEnv(**kwargs)
    obs, _ = env.reset(seed=seed, options=options)
    assert np.isfinite(obs).all()
    for action in action_list:
        if action.shape != (3,) or not np.isfinite(action).all():
            with pytest.raises(ValueError, match="shape|finite"):
                env.step(action)
            continue
        obs, reward, terminated, truncated, info = env.step(action)
        assert np.isfinite(obs).all() and np.isfinite(reward)
        assert np.all(np.abs(info["torque"]) <= kwargs["torque_limit"] + 1e-9)
        assert not terminated and not truncated
