import math
import warnings
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule, TrainFreq, TrainFrequencyUnit
from stable_baselines3.common.utils import LinearSchedule

from sb3_hdc.buffers import HDCReplayBuffer, PrioritizedHDCReplayBuffer
from sb3_hdc.checks import InvalidTypeError, check_bool, check_int, check_real
from sb3_hdc.encoders import check_observation_space
from sb3_hdc.hdcq.policies import HDCPolicy
from sb3_hdc.serialization import SafeSaveLoad
from sb3_hdc.tensors import to_numpy
from sb3_hdc.threads import check_n_threads, with_own_threads

SelfHDCQ = TypeVar("SelfHDCQ", bound="HDCQ")


def check_learning_rate(learning_rate: float | Schedule) -> None:
    """
    Refuse a learning rate that is not a finite number > 0, or a schedule whose value at the start of
    training (``progress_remaining = 1``) is not one. A schedule is called once, at 1.0; the values it
    gives later are checked as training reads them (:meth:`HDCQ.train`).

    :param learning_rate: a number or a schedule (a function of the remaining progress, from 1 to 0)
    :raises InvalidTypeError: (a ``TypeError`` and a ``ValueError``) if it is neither a number nor a callable, or
        the schedule gives no number
    :raises ValueError: if the number (or the schedule's value at 1.0) is not finite and > 0
    """
    if not callable(learning_rate):
        check_real("learning_rate", learning_rate, 0, low_open=True)
        return
    value = learning_rate(1.0)
    try:
        check_real("learning_rate(1.0)", value, 0, low_open=True)
    except InvalidTypeError as error:
        raise InvalidTypeError(f"{error}; the learning_rate schedule {learning_rate!r} must return numbers") from error
    except ValueError as error:
        raise ValueError(
            f"{error}; a learning_rate schedule maps the remaining progress (1 at the start of training, 0 at the "
            f"end) to a finite step size, > 0 at the start: {learning_rate!r} does not"
        ) from error


def check_train_freq(train_freq: int | tuple[int, str]) -> int | tuple[int, str]:
    """
    Refuse a ``train_freq`` SB3 would not take, or one that would never train: an integer >= 1, or a
    tuple ``(frequency >= 1, "step" or "episode")`` (a two-item list, as SB3 takes it, reads as the
    tuple). SB3's ``TrainFreq`` (what it converts either to) is passed through.

    Every refusal is a ``ValueError``, as SB3's (``train_freq="4"``, ``("1", "episode")``, ``(1, "close")``);
    a wrong type raises :class:`~sb3_hdc.checks.InvalidTypeError`, a ``TypeError`` too.

    :return: ``train_freq`` with its frequency as a Python int
    :raises InvalidTypeError: for another type (a string, a float, a string frequency)
    :raises ValueError: for a frequency < 1, another unit or another length
    """
    accepted = 'an integer >= 1, or a tuple (frequency >= 1, "step" or "episode")'
    if isinstance(train_freq, TrainFreq):
        return train_freq
    if isinstance(train_freq, list):  # SB3 indexes train_freq, so it takes [4, "step"] (a YAML config's form)
        train_freq = tuple(train_freq)
    if isinstance(train_freq, tuple):
        if len(train_freq) != 2:
            raise ValueError(f"train_freq must be {accepted}, got {train_freq!r}")
        frequency, unit = train_freq
        if unit not in ("step", "episode") and not isinstance(unit, TrainFrequencyUnit):
            raise ValueError(f"train_freq must be {accepted}, got the unit {unit!r}")
        return check_int("train_freq", frequency, 1, accepted=accepted), unit
    return check_int("train_freq", train_freq, 1, accepted=accepted)


def td_loss(td_errors: th.Tensor, huber_delta: float | None) -> th.Tensor:
    """
    The loss whose gradient steps HDCQ takes, per sample: ``(q_true - q_pred)^2 / 2`` (the paper's rule,
    ``huber_delta=None``), or the Huber loss with threshold ``delta`` (DQN's smooth L1 loss is ``delta=1``):
    quadratic within ``[-delta, delta]``, linear beyond.

    :param td_errors: ``q_true - q_pred``
    :param huber_delta: the Huber threshold, or None for the squared error
    """
    if huber_delta is None:
        return 0.5 * td_errors**2
    return th.nn.functional.huber_loss(td_errors, th.zeros_like(td_errors), reduction="none", delta=huber_delta)


def check_n_steps(replay_buffer_kwargs: dict[str, Any] | None, n_steps: int, gamma: float) -> int:
    """
    HDCQ's n-step return length, from the ``n_steps`` argument or from ``replay_buffer_kwargs``.

    ``replay_buffer_kwargs`` may name ``n_steps`` and ``gamma`` (SB3's way for a custom buffer class): its
    ``n_steps`` is taken when the ``n_steps`` argument is left at 1; any other disagreement is refused, since
    the returns would be discounted or cut otherwise than HDCQ bootstraps them. (``_setup_model`` gives the
    buffer HDCQ's ``n_steps`` and ``gamma``.)
    """
    kwargs = replay_buffer_kwargs or {}
    given = kwargs.get("n_steps", n_steps)
    if n_steps != 1 and given != n_steps:
        raise ValueError(f"n_steps={n_steps} and replay_buffer_kwargs['n_steps']={given!r} disagree; give one of them")
    if kwargs.get("gamma", gamma) != gamma:
        raise ValueError(
            f"replay_buffer_kwargs['gamma']={kwargs['gamma']!r} differs from gamma={gamma}: the n-step returns "
            "must be discounted by HDCQ's gamma; leave it out of replay_buffer_kwargs"
        )
    return check_int("replay_buffer_kwargs['n_steps']", given, 1)


class HDCQ(SafeSaveLoad, OffPolicyAlgorithm):
    """
    HDC Q-learning (ReactHD's HDC-RL, paper section IV-C).

    The Q-function is a set of action hypervectors ``A`` (see :class:`~sb3_hdc.HDCPolicy`),
    learned in closed form, with a target copy ``A'``, epsilon-greedy exploration and prioritized
    replay by surprise (:class:`~sb3_hdc.PrioritizedHDCReplayBuffer`). One gradient step on a
    mini-batch ``M`` of encoded transitions is::

        q_pred   = <A_(a_t), E_t>
        q_true   = r_t + gamma * max_a <A'_a, E_(t+1)>        (no bootstrap on termination)
        A_(a_t) += beta * w * (q_true - q_pred) * E_t           (mean over M)

    with ``beta`` the learning rate and ``w`` the importance-sampling weight. Averaging over the
    mini-batch makes this SGD on ``mean(w * (q_true - q_pred)^2) / 2``; with ``batch_size=1`` it
    is exactly the paper's per-sample rule. With ``huber_delta=c`` the step takes the TD error clipped
    to ``[-c, c]``, which makes it SGD on the Huber loss, as DQN's smooth L1 loss is; the surprise that
    prioritizes replay stays the unclipped ``|q_true - q_pred|``. With ``average_per_action=True`` each
    ``A_a`` takes the mean over the samples of action ``a`` instead: an action drawn once in the mini-batch
    moves by the paper's full per-sample step rather than ``1 / batch_size`` of it, so the
    actions that epsilon-greedy seldom takes learn as fast as the greedy one (a role Adam's
    per-weight step sizes play for DQN's output layer). ``E`` is scaled to unit norm (see
    :mod:`sb3_hdc.encoders`), so ``learning_rate`` does not depend on ``D``.

    ``HDCQ("LidarEnv")`` builds the default policy for a registered env id; ``HDCQ("HDCPolicy", env)``
    and keywords work as in SB3.

    :param policy: The policy model to use (``"HDCPolicy"``), or an env id (then ``env`` must be None)
    :param env: The environment to learn from (if registered in Gym, can be str)
    :param learning_rate: ``beta``, the step size of the closed-form update: a finite number > 0, or a
        function of the remaining progress from 1 to 0 (its value at 1 must be a finite number > 0, and
        every value it gives during training a finite number >= 0)
    :param buffer_size: size of the replay buffer (an integer >= 1)
    :param learning_starts: how many steps of the model to collect transitions for before learning starts
        (an integer >= 0)
    :param batch_size: Minibatch size for each gradient update (an integer >= 1)
    :param gamma: the discount factor, in [0, 1]
    :param train_freq: Update the model every ``train_freq`` steps (an integer >= 1). Alternatively pass a tuple
        of frequency and unit like ``(5, "step")`` or ``(2, "episode")``.
    :param gradient_steps: How many gradient steps to do after each rollout (see ``train_freq``), an integer >= 0.
        Set to ``-1`` means to do as many gradient steps as steps done in the environment
        during the rollout.
    :param replay_buffer_class: Replay buffer class to use. Default :class:`~sb3_hdc.PrioritizedHDCReplayBuffer`;
        :class:`~sb3_hdc.HDCReplayBuffer` samples uniformly (the paper's ablation without PER). Both
        store encodings; SB3's ``ReplayBuffer`` of raw observations is refused.
    :param replay_buffer_kwargs: Keyword arguments to pass to the replay buffer on creation
        (e.g. ``alpha``, ``importance_exponent`` of the prioritized buffer).
    :param n_steps: learn from ``n_steps``-step returns, as DQN's ``n_steps`` (an integer >= 1; 1, the default, is
        the paper's one-step rule): ``q_true = sum_(j<k) gamma^j r_(t+j) + gamma^k max_a <A'_a, E_(t+k)>``
        over ``k <= n_steps`` steps, cut at the end of an episode. Both HDC buffers compute it (HDCQ passes
        ``n_steps`` and ``gamma`` to them); ``replay_buffer_kwargs`` may name the same ``n_steps`` and ``gamma``
        but not others.
    :param target_update_interval: update the target hypervectors ``A' <- A`` every
        ``target_update_interval`` environment steps (an integer >= 1).
    :param exploration_fraction: fraction of entire training period over which the exploration rate is reduced,
        in [0, 1]
    :param exploration_initial_eps: initial value of random action probability, in [0, 1]
    :param exploration_final_eps: final value of random action probability, in [0, 1]
    :param average_per_action: average each action's update over its own samples in the mini-batch
        (True) instead of over the whole mini-batch (False, the default); a bool
    :param huber_delta: None (the default, the paper's rule): the step is proportional to the TD error, SGD on
        the squared error; a finite number ``c > 0``: the TD error is clipped to ``[-c, c]`` in the step, SGD on
        the Huber loss with threshold ``c`` (DQN's smooth L1 loss is ``c = 1``), so that a few large errors
        (the first bootstraps, rare terminations) do not swamp the step. ``train/loss`` logs the loss stepped on,
        ``train/clip_fraction`` the share of samples whose TD error was clipped
    :param n_threads: torch intra-op threads while the model learns and predicts (default 1: HDC's
        operations are small, extra threads only wait, and on a loaded machine they wait for a core).
        The caller's setting is restored afterwards; None leaves torch's setting alone
    :param stats_window_size: Window size for the rollout logging, specifying the number of episodes to average
        the reported success rate, mean episode length, and mean reward over (an integer >= 1)
    :param tensorboard_log: the log location for tensorboard (if None, no logging)
    :param policy_kwargs: additional arguments to be passed to the policy on creation: ``encoder``,
        ``dim`` (D), ``kappa``, ``history`` (L), ``encoder_kwargs`` (see :class:`~sb3_hdc.HDCPolicy`)
    :param verbose: Verbosity level: 0 for no output, 1 for info messages (such as device or wrappers used), 2 for
        debug messages (an integer >= 0)
    :param seed: Seed for the pseudo random generators (also draws the encoder's bases)
    :param device: Device (cpu, cuda, ...) on which the code should be run.
        Setting it to auto, the code will be run on the GPU if possible.
    :param _init_setup_model: Whether or not to build the network at the creation of the instance
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"HDCPolicy": HDCPolicy}
    exploration_schedule: Schedule
    policy: HDCPolicy
    replay_buffer: HDCReplayBuffer  # HDCReplayBuffer or PrioritizedHDCReplayBuffer: encodings, priority hooks

    def __init__(
        self,
        policy: str | type[HDCPolicy] = "HDCPolicy",
        env: GymEnv | str | None = None,
        learning_rate: float | Schedule = 0.2,
        buffer_size: int = 100_000,
        learning_starts: int = 1000,
        batch_size: int = 64,
        gamma: float = 0.99,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        replay_buffer_class: type[HDCReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        n_steps: int = 1,
        target_update_interval: int = 500,
        exploration_fraction: float = 0.1,
        exploration_initial_eps: float = 1.0,
        exploration_final_eps: float = 0.05,
        average_per_action: bool = False,
        huber_delta: float | None = None,
        n_threads: int | None = 1,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        if env is None and isinstance(policy, str) and policy not in self.policy_aliases:
            # HDCQ("LidarEnv"): the only positional argument is an env id
            policy, env = "HDCPolicy", policy
        # refuse bad arguments before anything is built (the env made from an id, the buffer, the policy)
        check_learning_rate(learning_rate)
        buffer_size = check_int("buffer_size", buffer_size, 1)
        learning_starts = check_int("learning_starts", learning_starts, 0)
        batch_size = check_int("batch_size", batch_size, 1)
        check_real("gamma", gamma, 0, 1)
        train_freq = check_train_freq(train_freq)
        gradient_steps = check_int(
            "gradient_steps",
            gradient_steps,
            -1,
            accepted="an integer >= 0, or -1 (as many gradient steps as env steps in the rollout)",
        )
        n_steps = check_int("n_steps", n_steps, 1)
        target_update_interval = check_int("target_update_interval", target_update_interval, 1)
        check_real("exploration_fraction", exploration_fraction, 0, 1)
        check_real("exploration_initial_eps", exploration_initial_eps, 0, 1)
        check_real("exploration_final_eps", exploration_final_eps, 0, 1)
        check_bool("average_per_action", average_per_action)
        if huber_delta is not None:
            check_real("huber_delta (or None)", huber_delta, 0, low_open=True)
            huber_delta = float(huber_delta)
        stats_window_size = check_int("stats_window_size", stats_window_size, 1)
        if not isinstance(verbose, bool):  # verbose=True reads as 1, as in SB3
            check_int("verbose", verbose, 0)
        for name, kwargs in (("policy_kwargs", policy_kwargs), ("replay_buffer_kwargs", replay_buffer_kwargs)):
            if kwargs is not None and not isinstance(kwargs, dict):
                raise InvalidTypeError(f"{name} must be a dict or None, got {kwargs!r}")
        n_steps = check_n_steps(replay_buffer_kwargs, n_steps, gamma)
        n_threads = check_n_threads(n_threads)
        if replay_buffer_class is None:
            replay_buffer_class = PrioritizedHDCReplayBuffer
        if not (isinstance(replay_buffer_class, type) and issubclass(replay_buffer_class, HDCReplayBuffer)):
            raise ValueError(
                f"replay_buffer_class must be an HDCReplayBuffer subclass (it stores encodings), got {replay_buffer_class}; "
                "accepted: PrioritizedHDCReplayBuffer (default, replay by surprise), HDCReplayBuffer (uniform)"
            )
        super().__init__(
            policy,
            env,  # type: ignore[arg-type]
            learning_rate,
            buffer_size,
            learning_starts,
            batch_size,
            tau=1.0,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            action_noise=None,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            optimize_memory_usage=False,
            n_steps=n_steps,
            policy_kwargs=policy_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device=device,
            seed=seed,
            sde_support=False,
            supported_action_spaces=(spaces.Discrete,),
            support_multi_env=True,
        )
        self.exploration_initial_eps = exploration_initial_eps
        self.exploration_final_eps = exploration_final_eps
        self.exploration_fraction = exploration_fraction
        self.target_update_interval = target_update_interval
        self.average_per_action = average_per_action
        self.huber_delta = huber_delta
        self.n_threads = n_threads
        # For updating the target hypervectors with multiple sb3_hdc.envs:
        self._n_calls = 0
        # "epsilon" for the epsilon-greedy exploration
        self.exploration_rate = 0.0

        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        check_observation_space(self.observation_space)
        # the buffer computes the returns; set here, so that a model loaded with another gamma (custom_objects)
        # discounts them as it bootstraps (__init__ checked the user's kwargs)
        self.replay_buffer_kwargs = {**self.replay_buffer_kwargs, "n_steps": self.n_steps, "gamma": self.gamma}
        with warnings.catch_warnings():
            # SB3 warns that n_steps is ignored by any replay_buffer_class; the HDC buffers take it in their kwargs
            warnings.filterwarnings("ignore", message=r"`n_steps=\d+` is ignored because a custom")
            super()._setup_model()
        self._attach_replay_buffer()
        self.exploration_schedule = LinearSchedule(
            self.exploration_initial_eps,
            self.exploration_final_eps,
            self.exploration_fraction,
        )
        if self.n_envs > 1 and self.n_envs > self.target_update_interval:
            warnings.warn(
                "The number of environments used is greater than the target network "
                f"update interval ({self.n_envs} > {self.target_update_interval}), "
                "therefore the target network will be updated after each call to env.step() "
                f"which corresponds to {self.n_envs} steps.",
                stacklevel=2,
            )

    def _attach_replay_buffer(self) -> None:
        """Give the HDC buffer the encoder and the surprise function it needs to store encodings."""
        self.replay_buffer.attach(self.policy.encoder, self._surprise)

    @th.no_grad()
    def _surprise(
        self,
        encodings: th.Tensor,
        actions: th.Tensor,
        rewards: th.Tensor,
        dones: th.Tensor,
        next_encodings: th.Tensor,
    ) -> th.Tensor:
        """
        The paper's surprise ``|q_true - q_pred|`` of transitions, with the current ``A`` and ``A'`` (the
        stored rewards scaled as training sees them, under ``VecNormalize(norm_reward=True)``).
        """
        if self._vec_normalize_env is not None:  # VecNormalize.normalize_reward scales only with norm_reward=True
            rewards = th.as_tensor(self._vec_normalize_env.normalize_reward(to_numpy(rewards)), device=rewards.device)
        return self.policy.td_errors(encodings, actions, rewards, dones, next_encodings, self.gamma).abs()

    def _on_step(self) -> None:
        """
        Update the exploration rate and target hypervectors if needed.
        This method is called in ``collect_rollouts()`` after each step in the environment.
        """
        self._n_calls += 1
        # Account for multiple environments: each call to step() corresponds to n_envs transitions
        if self._n_calls % max(self.target_update_interval // self.n_envs, 1) == 0:
            self.replay_buffer.flush_surprise()  # the pending priorities are those under the old target
            self.policy.update_target()

        self.exploration_rate = self.exploration_schedule(self._current_progress_remaining)
        self.logger.record("rollout/exploration_rate", self.exploration_rate)

    @th.no_grad()
    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        learning_rate = self.lr_schedule(self._current_progress_remaining)
        if not (math.isfinite(learning_rate) and learning_rate >= 0):  # refused before anything changes
            raise ValueError(
                f"The learning_rate schedule gave {learning_rate!r} at progress_remaining="
                f"{self._current_progress_remaining:.4g}; it must give finite numbers >= 0"
            )
        self.policy.set_training_mode(True)
        self.replay_buffer.anneal(self._current_progress_remaining)
        action_hypervectors = self.policy.action_hypervectors

        losses, surprises, clipped_shares = [], [], []
        for _ in range(gradient_steps):
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            encodings, next_encodings = replay_data.encodings, replay_data.next_encodings
            discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma
            td_errors = self.policy.td_errors(
                encodings, replay_data.actions, replay_data.rewards, replay_data.dones, next_encodings, discounts
            )
            # the gradient of the Huber loss is the TD error clipped to [-delta, delta]
            clipped = td_errors if self.huber_delta is None else td_errors.clamp(-self.huber_delta, self.huber_delta)
            weights = replay_data.weights
            step = clipped if weights is None else clipped * weights.reshape(-1)
            # A_(a_t) += beta * w * (q_true - q_pred) * E_t, averaged over the mini-batch (or over
            # each action's samples): one matmul, (n_actions, B) step per action and sample @ (B, D)
            actions = replay_data.actions.long().reshape(-1)
            per_action = th.zeros(action_hypervectors.shape[0], len(step), device=step.device)
            per_action[actions, th.arange(len(step), device=step.device)] = step
            if self.average_per_action:
                per_action /= th.bincount(actions, minlength=per_action.shape[0]).clamp_(min=1)[:, None]
            alpha = learning_rate if self.average_per_action else learning_rate / len(step)
            if not abs(alpha) <= th.finfo(action_hypervectors.dtype).max:
                raise RuntimeError(f"HDCQ diverged: the step {alpha:g} overflows float32; lower the learning rate")
            action_hypervectors.addmm_(per_action, encodings, alpha=alpha)
            # stop here: later steps and priorities would spread it (a max propagates inf and NaN, and
            # costs a tenth of isfinite().all() on a few thousand components)
            if not math.isfinite(float(action_hypervectors.abs().amax())):
                raise RuntimeError(
                    f"HDCQ diverged at update {self._n_updates + len(losses) + 1}: the action hypervectors overflowed "
                    f"(learning_rate={learning_rate:g}, td errors up to {float(td_errors.abs().max()):.3g}). Lower the "
                    "learning rate; the model's hypervectors are no longer usable"
                )
            surprise = td_errors.abs()
            self.replay_buffer.update_priorities(replay_data.indices, surprise)  # type: ignore[arg-type]
            losses.append(float(td_loss(td_errors, self.huber_delta).mean()))
            surprises.append(float(surprise.mean()))
            if self.huber_delta is not None:
                clipped_shares.append(float((surprise > self.huber_delta).float().mean()))

        self._n_updates += gradient_steps
        self.logger.record("train/learning_rate", learning_rate)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", np.mean(losses))
        self.logger.record("train/surprise", np.mean(surprises))
        if clipped_shares:  # as PPO's clip_fraction: the share of samples whose step the Huber loss clipped
            self.logger.record("train/clip_fraction", np.mean(clipped_shares))
        self.logger.record("train/action_hv_norm", float(action_hypervectors.norm(dim=1).mean()))
        if self.replay_buffer.importance_exponent is not None:
            self.logger.record("train/importance_exponent", self.replay_buffer.importance_exponent)

    def _sample_action(
        self,
        learning_starts: int,
        action_noise: ActionNoise | None = None,
        n_envs: int = 1,
    ) -> tuple[np.ndarray, np.ndarray]:
        """
        Epsilon-greedy action for the rollout, as :meth:`predict` gives it (the same random draws),
        but the greedy action comes from the encoding the HDC buffer has just made of
        ``self._last_obs`` (it was the next observation of the transition stored last), so the
        scans are not encoded twice. That encoding is bundled from frames encoded one scan at a
        time; batched matmuls may round differently, so in rare ties a sign bit, and then an
        action, can differ from ``predict``'s.
        """
        if self.num_timesteps < learning_starts:
            action, _ = super()._sample_action(learning_starts, action_noise, n_envs)
        else:
            assert self._last_obs is not None, "self._last_obs was not set"
            if np.random.rand() < self.exploration_rate:
                action = np.array([self.action_space.sample() for _ in range(n_envs)])
            else:
                action = self._greedy_rollout_actions(np.asarray(self._last_obs))
        # the env takes actions start..start+n-1; the buffer (and the update) indices 0..n-1
        start = self.policy.action_start
        return action, (action - start if start else action)

    @th.no_grad()
    def _greedy_rollout_actions(self, observations: np.ndarray) -> np.ndarray:
        """Greedy env actions for the envs' current observations, encoding only those the buffer has not."""
        cached = [self.replay_buffer.last_encoding(env, observations[env]) for env in range(len(observations))]
        missing = [env for env, encoding in enumerate(cached) if encoding is None]
        if missing:
            obs_tensor, _ = self.policy.obs_to_tensor(observations[missing])
            for env, encoding in zip(missing, self.policy.encode(obs_tensor)):  # type: ignore[arg-type]
                cached[env] = encoding
        greedy = self.policy.q_values(th.stack(cached)).argmax(dim=1)  # type: ignore[arg-type]
        return to_numpy(self.policy.to_env_actions(greedy))

    @with_own_threads
    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """
        Overrides the base_class predict function to include epsilon-greedy exploration.

        :param observation: the input observation
        :param state: The last states (can be None, used in recurrent policies)
        :param episode_start: The last masks (can be None, used in recurrent policies)
        :param deterministic: Whether or not to return deterministic actions.
        :return: the model's action (env actions, ``start..start+n-1`` of the ``Discrete`` action space;
            shape ``(0,)`` for an empty batch) and the next state (used in recurrent policies)
        """
        if not deterministic and np.random.rand() < self.exploration_rate:
            if self.policy.is_vectorized_observation(observation):
                n_batch = np.asarray(observation).shape[0]
                action = np.array([self.action_space.sample() for _ in range(n_batch)], dtype=self.action_space.dtype)
            else:
                action = np.array(self.action_space.sample())
        else:
            action, state = self.policy.predict(observation, state, episode_start, deterministic)
        return action, state

    @with_own_threads
    def learn(
        self: SelfHDCQ,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "HDCQ",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfHDCQ:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        # No optimizer: the action hypervectors are updated in closed form.
        return ["policy"], []
