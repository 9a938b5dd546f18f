from sb3_hdc.hdcq.hdcq import HDCQ
from sb3_hdc.hdcq.policies import HDCPolicy, StreamingActor

__all__ = ["HDCQ", "HDCPolicy", "StreamingActor"]
