"""rl-baselines3-zoo's train.py with sb3-slgail's algorithms: ``python train.py --algo slgail --env PhantomOmniTracking-v0``."""

from slgail_paper.zoo import train

if __name__ == "__main__":
    train()
