"""rl-baselines3-zoo's enjoy.py with sb3-slgail's algorithms: ``python enjoy.py --algo slgail --env PhantomOmniTracking-v0 -f logs``."""

from slgail_paper.zoo import enjoy

if __name__ == "__main__":
    enjoy()
