import envs  # noqa: F401  (registers the robot world's env ids, which the algorithms accept by name)
from sb3_hdc.hdcq.hdcq import HDCQ
from sb3_hdc.hdcq.policies import HDCPolicy, StreamingActor

__all__ = ["HDCQ", "HDCPolicy", "StreamingActor"]
