import os

from hypothesis import settings

# Deterministic property tests: a fixed derandomised profile, so the suite gives the same verdict every run.
settings.register_profile("mjilc", derandomize=True, deadline=None, max_examples=60)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "mjilc"))
