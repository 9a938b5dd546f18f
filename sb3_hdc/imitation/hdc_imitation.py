"""
HDC imitation learning (ReactHD's HDC-IL, paper section IV-B and Algorithm 1).

Learns one action hypervector per action from expert demonstrations with the same encoders and the
same policy structure as :class:`~sb3_hdc.HDCQ` (an :class:`~sb3_hdc.HDCPolicy`), so a learned
model can start an HDCQ for RL fine-tuning (:meth:`HDCImitation.to_hdcq`).
"""

import pathlib
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.logger import Logger, configure
from stable_baselines3.common.type_aliases import PyTorchObs
from tqdm import tqdm

from sb3_hdc import serialization
from sb3_hdc.checks import InvalidTypeError, check_bool, check_int, check_real
from sb3_hdc.deploy.runtime import stop_when_unsure
from sb3_hdc.hdcq.policies import HDCPolicy
from sb3_hdc.imitation.data import (
    PolicyLearner,
    action_indices,
    as_demonstrations,
    check_action,
    resolve_spaces,
    split_episodes,
)
from sb3_hdc.imitation.metrics import accuracy, confusion_matrix, negative_aware_accuracy
from sb3_hdc.tensors import to_numpy
from sb3_hdc.threads import check_n_threads, with_own_threads


def hard_negative_weights(similarities: th.Tensor, negative: int) -> th.Tensor:
    """
    Algorithm 1, lines 4-7: the difficulty of each sample labelled with the negative action.

    ``V = onehot(negative) - softmax(similarities)``. The paper takes ``mean(V)``, but both vectors
    sum to 1, so that mean is 0 for every sample; we take ``mean(|V|) = 2 (1 - p_negative) / A``,
    which ranks samples the same way the paper intends: the less the model believes 'stop', the harder.

    :param similarities: ``(n, A)`` similarities of the negative samples to every action hypervector
    :param negative: index of the negative action
    :return: ``(n,)`` non-negative weights
    """
    onehot = th.zeros_like(similarities)
    onehot[:, negative] = 1.0
    return (onehot - th.softmax(similarities, dim=1)).abs().mean(dim=1)


def hard_negatives(weights: np.ndarray, n_draw: int, rng: np.random.Generator) -> np.ndarray:
    """
    Algorithm 1, lines 8-9: draw ``n_draw`` negative samples by weighted sampling (without
    replacement while there are enough samples with a positive weight).

    :return: indices into ``weights``
    """
    n_draw = int(min(n_draw, len(weights)))
    total = float(weights.sum())
    if n_draw <= 0:
        return np.zeros(0, dtype=np.int64)
    if total <= 0:
        return rng.choice(len(weights), size=n_draw, replace=False)
    replace = n_draw > int(np.count_nonzero(weights))
    return rng.choice(len(weights), size=n_draw, replace=replace, p=weights / total)


class _Average:
    """
    The averaged perceptron (Freund and Schapire, 1999): the live action hypervectors that retraining
    corrects, and, when ``averaged``, the running mean of their states after every mini-batch, which the
    model then acts with (otherwise it acts with the live ones, and no mean is kept).
    """

    def __init__(self, start: th.Tensor, averaged: bool = True) -> None:
        self.live = start.clone()
        self.total = th.zeros_like(start) if averaged else None
        self.steps = 0

    def add(self) -> None:
        if self.total is not None:
            self.total += self.live
            self.steps += 1

    def mean(self) -> th.Tensor:
        """The hypervectors the model acts with: the running mean when averaged (before any step, and otherwise,
        the live ones)."""
        return self.total / self.steps if self.total is not None and self.steps else self.live


@serialization.register_safe_class
class HDCImitationPolicy(HDCPolicy):
    """
    :class:`~sb3_hdc.HDCPolicy` acting by :func:`stop_when_unsure`; the same parameters, so its
    state loads into an HDCQ policy unchanged.

    :param stop_margin: the margin of :func:`stop_when_unsure` (0: argmax)
    :param negative_action: the negative action's index, its env action minus the action space's ``start``
        (None: argmax)
    """

    def __init__(self, *args: Any, stop_margin: float = 0.0, negative_action: int | None = 0, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.stop_margin, self.negative_action = stop_margin, negative_action

    def decide(self, encodings: th.Tensor) -> th.Tensor:
        """Action indices (env action minus ``start``) for a batch of encodings, ``(B,)``."""
        return stop_when_unsure(self.q_values(encodings), self.negative_action, self.stop_margin)

    def _predict(self, observation: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        return self.to_env_actions(self.decide(self.encode(observation)).reshape(-1))

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(stop_margin=self.stop_margin, negative_action=self.negative_action)
        return data


class HDCImitation(PolicyLearner):
    """
    HDC imitation learning with iterative retraining and hard-negative mining.

    Training (:meth:`learn`): the demonstrations are encoded once. Before each epoch, if mining is
    on, the samples of the negative action (default 0, 'stop') are weighted by how hard they are for
    the current model (:func:`hard_negative_weights`) and ``hard_negative_ratio * N~`` of them are
    drawn (:func:`hard_negatives`; ``N~`` = mean sample count of the other actions); the epoch runs
    on those plus every non-negative sample. For each misclassified sample with encoding ``Q``::

        A_miss -= learning_rate * Q        A_true += learning_rate * Q

    Samples are processed in mini-batches of ``batch_size``: a batch is classified with the model
    as it stands, then all its corrections are applied (``batch_size=1`` is the strictly sequential
    rule). The action hypervectors start from one single-pass bundle per action. With ``averaged``
    the corrections go to live hypervectors and the model acts with their mean over every mini-batch
    so far (the averaged perceptron); by default, with the live ones. After each epoch
    the validation accuracies of the model that acts are logged; the epoch with the best plain validation accuracy is kept
    (not the best negative-aware one: a model that always stops scores 100% on that metric).

    Actions are env actions throughout (demonstrations, ``negative_action``, :meth:`predict`): for a
    ``Discrete(n, start)`` space, ``start..start+n-1``; the action hypervectors are indexed by
    ``action - start`` (as are the rows and columns of :meth:`evaluate`'s confusion matrix).

    :param env: the env (or env id) the demonstrations come from; gives the spaces
    :param observation_space: the observation space, when no env is given
    :param action_space: the (Discrete) action space, when no env is given
    :param learning_rate: step of the retraining update (a finite number > 0)
    :param negative_action: the negative class ``H`` (default 0, 'stop'), an action of the action space;
        None for tasks without one
    :param hard_negative_mining: draw hard negatives before each epoch (Algorithm 1); a bool
    :param hard_negative_ratio: hard negatives drawn per epoch, in units of ``N~`` (Algorithm 1's ratio, a
        finite number >= 0; ``alpha`` here is only the replay priority exponent)
    :param stop_margin: act by :func:`stop_when_unsure` with this margin (a finite number >= 0): choose 'stop' unless the
        best action beats it by ``stop_margin * |its similarity|`` (default 0: the paper's argmax).
        The retraining updates do not use it, but the epoch kept is the one with the best validation
        accuracy when acting by this rule. It can be changed after training (``model.stop_margin =
        0.3``), which changes how the model acts, not which epoch was kept
    :param similarity_weighted: scale each correction by ``1 - cos(Q, A_true)`` (an OnlineHD-style
        variant; off by default: the paper's rule); a bool
    :param averaged: act with the mean of the action hypervectors over every mini-batch of retraining so far,
        the averaged perceptron (default False: the last ones, as the paper). The mean keeps what the
        corrections agree on and drops the last ones' noise; it stops more, which raises negative-aware accuracy
        and lowers the closed-loop score (docs/algorithms.md, "Averaged retraining"); a bool
    :param batch_size: samples classified before their corrections are applied (an integer >= 1)
    :param patience: stop :meth:`learn` early after this many epochs without a better validation accuracy
        (an integer >= 1, default 10; None: run every epoch asked for). The epoch kept is the best one seen, so
        stopping changes only how long the search runs. Chosen by ``python -m benchmarks.il_early_stopping`` on
        tuning seeds 0-4 (30 epochs, the default encoder): patience 10 and 5 are both level with every epoch on
        the four LiDAR tasks' test, negative-aware and closed-loop scores; 10 keeps each mean accuracy within
        2 points (5 drops AVO's by 4) and cuts the fit by 17% (AVO) to 44% (NAV2)
    :param validation_fraction: fraction of the episodes held out for validation, in [0, 1)
    :param policy_kwargs: encoder settings as for HDCQ (``encoder``, ``dim``, ``kappa``, ``history``, ``encoder_kwargs``)
    :param n_threads: torch intra-op threads while the model learns and predicts (default 1, as
        :class:`~sb3_hdc.HDCQ`; the caller's setting is restored afterwards; None leaves it alone)
    :param tensorboard_log: the log location for tensorboard (if None, no logging)
    :param verbose: 0 quiet, 1 per-epoch accuracies (an integer >= 0)
    :param seed: seed of the encoder bases, the split and the sampling
    :param device: torch device (``"auto"``: cuda if available)
    """

    def __init__(
        self,
        env: gym.Env | str | None = None,
        observation_space: spaces.Space | None = None,
        action_space: spaces.Space | None = None,
        learning_rate: float = 1.0,
        negative_action: int | None = 0,
        hard_negative_mining: bool = True,
        hard_negative_ratio: float = 1.0,
        stop_margin: float = 0.0,
        similarity_weighted: bool = False,
        averaged: bool = False,
        batch_size: int = 32,
        patience: int | None = 10,
        validation_fraction: float = 0.1,
        policy_kwargs: dict[str, Any] | None = None,
        n_threads: int | None = 1,
        tensorboard_log: str | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
    ) -> None:
        # refuse bad arguments before anything is built or seeded
        check_real("learning_rate", learning_rate, 0, low_open=True)
        check_bool("hard_negative_mining", hard_negative_mining)
        check_real("hard_negative_ratio", hard_negative_ratio, 0)
        check_real("stop_margin", stop_margin, 0)
        check_bool("similarity_weighted", similarity_weighted)
        check_bool("averaged", averaged)
        batch_size = check_int("batch_size", batch_size, 1)
        patience = None if patience is None else check_int("patience", patience, 1)
        check_real("validation_fraction", validation_fraction, 0, 1, high_open=True)
        if policy_kwargs is not None and not isinstance(policy_kwargs, dict):
            raise InvalidTypeError(f"policy_kwargs must be a dict or None, got {policy_kwargs!r}")
        check_n_threads(n_threads)
        if not isinstance(verbose, bool):
            check_int("verbose", verbose, 0)
        observation_space, action_space = resolve_spaces(env, observation_space, action_space)
        check_action("negative_action", negative_action, action_space, allow_none=True)
        self.observation_space, self.action_space = observation_space, action_space
        self.learning_rate, self.negative_action = learning_rate, negative_action
        self.hard_negative_mining = hard_negative_mining and negative_action is not None
        self.hard_negative_ratio, self.similarity_weighted = hard_negative_ratio, similarity_weighted
        self.averaged = averaged
        self.batch_size, self.patience, self.validation_fraction = batch_size, patience, validation_fraction
        self.policy_kwargs = dict(policy_kwargs or {})
        self.n_threads = check_n_threads(n_threads)
        self.tensorboard_log, self.verbose, self.seed = tensorboard_log, verbose, seed
        self._setup_device(device, seed)
        self.policy = HDCImitationPolicy(
            observation_space,
            action_space,
            lambda _: learning_rate,
            negative_action=self._negative_index,
            **self.policy_kwargs,
        ).to(self.device)
        self.stop_margin = stop_margin  # checked by the setter
        self.epoch_log: list[dict[str, float]] = []  # one record per epoch
        self.n_epochs = 0

    @th.no_grad()
    def _epoch_indices(self, similarities: th.Tensor, labels: th.Tensor, rng: np.random.Generator) -> np.ndarray:
        """
        The samples of one epoch: every sample, or with mining the non-negatives plus hard negatives.

        :param similarities: ``(N, A)`` similarities of the training samples to the current action hypervectors
        """
        all_indices = np.arange(len(labels))
        if not self.hard_negative_mining:
            return rng.permutation(all_indices)
        labels_np = to_numpy(labels)
        negative = self._negative_index
        is_negative = labels_np == negative
        negatives, others = all_indices[is_negative], all_indices[~is_negative]
        if len(negatives) == 0 or len(others) == 0:
            return rng.permutation(all_indices)
        counts = np.bincount(labels_np[others], minlength=self.action_space.n)
        n_tilde = counts[counts > 0].mean()
        negative_similarities = similarities[th.as_tensor(negatives, device=similarities.device)]
        weights = to_numpy(hard_negative_weights(negative_similarities, negative), np.float64)  # type: ignore[arg-type]
        drawn = negatives[hard_negatives(weights, int(round(self.hard_negative_ratio * n_tilde)), rng)]
        return rng.permutation(np.concatenate([others, drawn]))

    @th.no_grad()
    def _retrain(self, encodings: th.Tensor, labels: th.Tensor, order: np.ndarray, average: "_Average") -> int:
        """
        One pass of iterative retraining over ``order`` on the live hypervectors ``average.live``, adding
        them to the running mean after every mini-batch; returns the number of corrections.
        """
        action_hvs = average.live
        corrections = 0
        for start in range(0, len(order), self.batch_size):
            batch = th.as_tensor(order[start : start + self.batch_size], device=encodings.device)
            queries, truth = encodings[batch], labels[batch]
            predicted = (queries @ action_hvs.T).argmax(dim=1)
            missed = predicted != truth
            if bool(missed.any()):
                queries, truth, predicted = queries[missed], truth[missed], predicted[missed]
                # A_true += lr * Q ; A_miss -= lr * Q
                if self.similarity_weighted:
                    cosine = th.nn.functional.cosine_similarity(queries, action_hvs[truth], dim=1)
                    queries = queries * (1 - cosine)[:, None]
                action_hvs.index_add_(0, truth, queries, alpha=self.learning_rate)
                action_hvs.index_add_(0, predicted, queries, alpha=-self.learning_rate)
                corrections += len(truth)
            average.add()
        return corrections

    @property
    def stop_margin(self) -> float:
        """The margin of :func:`stop_when_unsure` the model acts with (0: argmax)."""
        return self.policy.stop_margin

    @stop_margin.setter
    def stop_margin(self, margin: float) -> None:
        check_real("stop_margin", margin, 0)
        self.policy.stop_margin = float(margin)

    @property
    def _negative_index(self) -> int | None:
        """The negative action's row of the action hypervectors (``negative_action - start``), or None."""
        if self.negative_action is None:
            return None
        return self.negative_action - int(self.action_space.start)

    def _scores(self, similarities: th.Tensor, labels: th.Tensor) -> dict[str, float]:
        """Scores of action indices (``labels``: env action minus ``start``)."""
        negative = self._negative_index
        predicted = to_numpy(stop_when_unsure(similarities, negative, self.policy.stop_margin))
        truth = to_numpy(labels)
        return {
            "negative_aware_accuracy": negative_aware_accuracy(truth, predicted, negative),
            "accuracy": accuracy(truth, predicted),
        }

    @with_own_threads
    def learn(
        self,
        demonstrations: Any,
        epochs: int = 30,
        progress_bar: bool = False,
        tb_log_name: str = "HDCImitation",
        reset: bool = True,
    ) -> "HDCImitation":
        """
        Learn the action hypervectors from demonstrations.

        A refused call (bad arguments, demonstrations that do not fit) leaves the model as it was.

        :param demonstrations: a demonstration file (``.npz`` of :mod:`sb3_hdc.envs.demonstrations`), a dict
            with ``observations`` and ``actions`` (env actions; and optionally ``episode_starts``), or a
            ``(observations, actions)`` pair
        :param epochs: retraining epochs at most (an integer >= 1; fewer with ``patience``)
        :param progress_bar: show a progress bar over epochs (a bool)
        :param tb_log_name: tensorboard run name
        :param reset: start from scratch (False: continue from the current hypervectors); a bool
        :raises ValueError: if the demonstrations do not fit the spaces
        """
        epochs = check_int("epochs", epochs, 1)
        check_bool("progress_bar", progress_bar)
        check_bool("reset", reset)
        data = as_demonstrations(demonstrations, self.observation_space, self.action_space)
        rng = np.random.default_rng(self.seed)
        train_idx, val_idx = split_episodes(data, self.validation_fraction, rng)
        logger = self._logger(tb_log_name)
        start = time.perf_counter()
        encodings = self.policy.encoder.encode_sequence(data.observations)
        labels = th.as_tensor(action_indices(data.actions, self.action_space), device=self.device)
        train_enc, train_lab = encodings[train_idx], labels[train_idx]
        val_enc, val_lab = (encodings[val_idx], labels[val_idx]) if len(val_idx) else (train_enc, train_lab)
        self.encoding_seconds = time.perf_counter() - start
        action_hvs = self.policy.action_hypervectors
        if reset:
            # single-pass initialisation: A_a = sum of the encodings labelled a
            action_hvs.zero_()
            action_hvs.index_add_(0, train_lab, train_enc)
            self.epoch_log, self.n_epochs = [], 0
        best, best_epoch = (-1.0, action_hvs.clone()), self.n_epochs
        average = _Average(action_hvs, self.averaged)
        # similarities of the training samples to the current model: the hard negatives of the next
        # epoch are mined from the same ones that score this epoch (one matmul per epoch, not two)
        train_similarities = self.policy.q_values(train_enc)
        for _ in tqdm(range(epochs), desc="HDCImitation epochs", disable=not progress_bar):
            order = self._epoch_indices(train_similarities, train_lab, rng)
            corrections = self._retrain(train_enc, train_lab, order, average)
            action_hvs.copy_(average.mean())  # the model that acts and is scored
            self.n_epochs += 1
            train_similarities = self.policy.q_values(train_enc)
            val_similarities = self.policy.q_values(val_enc)
            train_scores, val_scores = self._scores(train_similarities, train_lab), self._scores(val_similarities, val_lab)
            record = {
                "epoch": self.n_epochs,
                "seconds": time.perf_counter() - start,
                "corrections": corrections,
                "epoch_samples": len(order),
                **{f"train_{k}": v for k, v in train_scores.items()},
                **{f"val_{k}": v for k, v in val_scores.items()},
            }
            self.epoch_log.append(record)
            for key, value in record.items():
                if key != "epoch":
                    logger.record(f"train/{key}", value)
            logger.dump(step=self.n_epochs)
            if self.verbose:
                print(
                    f"epoch {self.n_epochs}: val negative-aware {val_scores['negative_aware_accuracy']:.3f}, "
                    f"val accuracy {val_scores['accuracy']:.3f}, corrections {corrections}"
                )
            if val_scores["accuracy"] > best[0]:
                best, best_epoch = (val_scores["accuracy"], action_hvs.clone()), self.n_epochs
            elif self.patience is not None and self.n_epochs - best_epoch >= self.patience:
                break
        action_hvs.copy_(best[1])
        self.best_validation_accuracy = best[0]
        self.train_seconds = time.perf_counter() - start
        self.validation_indices = val_idx
        return self

    def _logger(self, tb_log_name: str) -> Logger:
        if self.tensorboard_log is None:
            return configure(None, ["stdout"] if self.verbose > 1 else [])
        run = 1
        while (pathlib.Path(self.tensorboard_log) / f"{tb_log_name}_{run}").exists():
            run += 1
        return configure(str(pathlib.Path(self.tensorboard_log) / f"{tb_log_name}_{run}"), ["tensorboard"])

    # --- using the model -----------------------------------------------------------------------

    def evaluate(self, demonstrations: Any) -> dict[str, Any]:
        """
        Negative-aware accuracy, accuracy and confusion matrix on demonstrations (the matrix's row
        and column ``i`` are the env action ``start + i``).
        """
        data = as_demonstrations(demonstrations, self.observation_space, self.action_space)
        truth = action_indices(data.actions, self.action_space)
        predicted = to_numpy(self.policy.decide(self.policy.encoder.encode_sequence(data.observations)))
        return {
            "negative_aware_accuracy": negative_aware_accuracy(truth, predicted, self._negative_index),
            "accuracy": accuracy(truth, predicted),
            "confusion_matrix": confusion_matrix(truth, predicted, int(self.action_space.n)),
        }

    def to_hdcq(self, env: gym.Env | str, **hdcq_kwargs: Any) -> Any:
        """
        An :class:`~sb3_hdc.HDCQ` whose encoder and action hypervectors (and target copy) are this
        model's, for RL fine-tuning: the IL and RL models share one structure.

        :param env: the env to fine-tune on (same spaces)
        :param hdcq_kwargs: further HDCQ arguments (``policy_kwargs`` are this model's)
        """
        from sb3_hdc.hdcq import HDCQ

        if "policy_kwargs" in hdcq_kwargs and hdcq_kwargs["policy_kwargs"] != self.policy_kwargs:
            raise ValueError("to_hdcq uses this model's policy_kwargs; do not pass different ones")
        model = HDCQ("HDCPolicy", env, policy_kwargs=self.policy_kwargs, device=self.device, **hdcq_kwargs)
        if model.observation_space != self.observation_space or model.action_space != self.action_space:
            raise ValueError(
                f"The env's spaces {model.observation_space}, {model.action_space} differ from the model's "
                f"{self.observation_space}, {self.action_space}"
            )
        # the (empty) buffer takes the encoder's new bases with its first stored frame
        model.policy.load_state_dict(self.policy.state_dict())
        model.policy.update_target()
        return model

    # --- saving --------------------------------------------------------------------------------

    _saved_attributes = (
        "observation_space",
        "action_space",
        "learning_rate",
        "negative_action",
        "hard_negative_mining",
        "hard_negative_ratio",
        "stop_margin",
        "similarity_weighted",
        "averaged",
        "batch_size",
        "patience",
        "validation_fraction",
        "policy_kwargs",
        "n_threads",
        "seed",
        "epoch_log",
        "n_epochs",
    )

    def save(self, path: str | pathlib.Path) -> None:
        """Save the model (hypervectors, encoder bases, settings) to a zip file, atomically, without pickle."""
        data = {name: getattr(self, name) for name in self._saved_attributes}
        serialization.write_zip(path, data, {"policy": self.policy.state_dict()})

    @classmethod
    def load(cls, path: str | pathlib.Path, device: th.device | str = "auto", trusted: bool = False) -> "HDCImitation":
        """
        Load a model saved with :meth:`save`.

        :param path: the zip file
        :param device: the device to load onto
        :param trusted: also unpickle pickled attributes (runs code from the file: only for files you trust)
        """
        data, params, _ = serialization.read_zip(path, device=device, trusted=trusted)
        if "policy" not in params or "hard_negative_mining" not in data:
            raise ValueError(f"{path} is not an HDCImitation model file")
        data.setdefault("averaged", False)  # files from before averaged retraining and early stopping
        data.setdefault("patience", None)
        serialization.check_finite(params, path)
        missing = [name for name in cls._saved_attributes if name not in data]
        if missing:
            raise ValueError(f"{path} is not a model file of this version of HDCImitation: it lacks {missing}")
        settings = {k: data[k] for k in cls._saved_attributes if k not in ("epoch_log", "n_epochs")}
        model = cls(device=device, **settings)
        model.policy.load_state_dict(params["policy"])
        model.epoch_log, model.n_epochs = data["epoch_log"], data["n_epochs"]
        return model
