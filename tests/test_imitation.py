import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_hdc import HDCQ, BehaviorCloning, HDCImitation, SinglePassHDC
from sb3_hdc.envs import demonstrations
from sb3_hdc.imitation import (
    closed_loop_score,
    confusion_matrix,
    hard_negative_weights,
    hard_negatives,
    negative_aware_accuracy,
    stop_when_unsure,
)
from sb3_hdc.imitation.baselines import BCPolicy
from sb3_hdc.imitation.data import as_demonstrations, split_episodes
from sb3_hdc.imitation.hdc_imitation import _Average


def test_negative_aware_accuracy_on_hand_made_labels():
    labels = np.array([0, 0, 1, 2, 3, 3])
    predictions = np.array([0, 1, 1, 0, 2, 3])
    # stop->stop ok, stop->1 wrong, 1->1 ok, 2->stop ok, 3->2 wrong, 3->3 ok
    assert negative_aware_accuracy(labels, predictions) == pytest.approx(4 / 6)
    assert negative_aware_accuracy(labels, predictions, negative=None) == pytest.approx(3 / 6)
    assert confusion_matrix(labels, predictions, 4).tolist() == [[1, 1, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 1]]
    with pytest.raises(ValueError, match="differ in shape"):
        negative_aware_accuracy(labels, predictions[:3])


def test_hard_negative_mining_on_a_hand_built_case():
    # three 'stop' samples: the model is sure of the first, unsure of the second, wrong on the third
    similarities = th.tensor([[10.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 5.0, 0.0]])
    weights = hard_negative_weights(similarities, negative=0).numpy()
    assert weights[0] < weights[1] < weights[2]
    probabilities = th.softmax(similarities, dim=1)[:, 0].numpy()
    assert np.allclose(weights, 2 * (1 - probabilities) / 3, rtol=1e-3)
    rng = np.random.default_rng(0)
    draws = np.concatenate([hard_negatives(weights.astype(np.float64), 1, rng) for _ in range(2000)])
    counts = np.bincount(draws, minlength=3)
    assert counts[2] > counts[1] > counts[0]
    assert len(set(hard_negatives(weights.astype(np.float64), 3, rng))) == 3  # without replacement


def _two_class_toy(n=200, seed=0):
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 2, n)
    features = rng.normal(0, 0.3, (n, 2)) + np.where(labels[:, None] == 1, 1.0, -1.0)
    return features.astype(np.float32), labels


def _nuisance_toy(n=200, seed=0):
    """
    Two classes told apart by feature 0 alone (class 1 iff x0 > 0); feature 1 is a nuisance that
    is the same level (0 <= x1 < 0.375, one of 16 levels over [-3, 3]) for every class-1 sample and
    that level or the next for class 0. Bundling gives the concentrated class-1 feature 1 far more
    weight than class 0's spread feature 0, so a class-0 sample at that level looks like class 1.
    """
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 2, n)
    x0 = np.where(labels == 1, rng.uniform(0, 3, n), rng.uniform(-3, 0, n))
    x1 = np.where(labels == 1, rng.uniform(0, 0.375, n), rng.uniform(0, 0.75, n))
    return np.stack([x0, x1], axis=1).astype(np.float32), labels


def test_retraining_fixes_what_single_pass_bundling_gets_wrong():
    features, labels = _nuisance_toy()
    test_features, test_labels = _nuisance_toy(seed=1)
    space, actions = spaces.Box(-3, 3, (2,), np.float32), spaces.Discrete(2)
    single = SinglePassHDC(observation_space=space, action_space=actions, dim=512, seed=0)
    single.learn((features, labels), validation_fraction=0.0)
    model = HDCImitation(
        observation_space=space,
        action_space=actions,
        negative_action=None,
        validation_fraction=0.0,
        seed=0,
        policy_kwargs=dict(encoder="level", dim=512),
    )
    # the same encoder and bases: the two differ only in how the action hypervectors are learned
    for name, basis in single.policy.encoder.state_dict().items():
        assert th.equal(basis, model.policy.encoder.state_dict()[name]), name
    model.learn((features, labels), epochs=10)

    single_wrong = single.predict(test_features)[0] != test_labels
    # single-pass misses a clear share of the (separable) test set, and only in the way bundling
    # predicts: class-0 samples at class 1's nuisance level taken for class 1
    assert single_wrong.mean() > 0.1
    assert np.all(test_labels[single_wrong] == 0) and np.all(test_features[single_wrong, 1] < 0.375)
    # retraining fixes those: every one of them, and nearly all of the test set
    retrained = model.predict(test_features)[0]
    assert np.all(retrained[single_wrong] == test_labels[single_wrong])
    assert (retrained == test_labels).mean() >= 0.98
    epoch_log = model.epoch_log
    assert epoch_log[0]["corrections"] > 0 and epoch_log[-1]["corrections"] == 0
    assert epoch_log[-1]["train_accuracy"] == 1.0


def _two_action_model(**kwargs):
    """HDC-IL on two features and two actions, without a negative action, at D = 64."""
    space = spaces.Box(-1, 1, (2,), np.float32)
    return HDCImitation(
        observation_space=space,
        action_space=spaces.Discrete(2),
        negative_action=None,
        seed=0,
        policy_kwargs=dict(dim=64),
        **kwargs,
    )


def test_retraining_update_rule_on_one_sample():
    model = _two_action_model(learning_rate=0.5)
    query = model.policy.encoder.encode_sequence(np.array([[0.3, -0.2]], dtype=np.float32))
    model.policy.action_hypervectors.copy_(th.stack([query[0], -query[0]]))  # predicts 0
    before = model.policy.action_hypervectors.clone()
    average = _Average(before)
    corrections = model._retrain(query, th.tensor([1]), np.array([0]), average)
    assert corrections == 1
    assert th.allclose(average.live[0], before[0] - 0.5 * query[0])
    assert th.allclose(average.live[1], before[1] + 0.5 * query[0])
    assert th.equal(model.policy.action_hypervectors, before)  # retraining corrects the live copy only


def test_averaged_retraining_acts_with_the_mean_of_every_step():
    model = _two_action_model(batch_size=1)
    queries = model.policy.encoder.encode_sequence(np.array([[0.3, -0.2], [-0.5, 0.4]], dtype=np.float32))
    start = th.stack([queries[0], -queries[0]])  # predicts 0 for the first query
    average = _Average(start)
    model._retrain(queries, th.tensor([1, 0]), np.array([0, 1]), average)
    after_first = start + th.stack([-queries[0], queries[0]])  # learning rate 1: A_0 -= Q, A_1 += Q
    second_missed = bool((queries[1] @ after_first.T).argmax() != 0)
    after_second = after_first + (th.stack([queries[1], -queries[1]]) if second_missed else 0)
    assert th.allclose(average.live, after_second)
    assert th.allclose(average.mean(), (after_first + after_second) / 2)


class _AlwaysStop:
    """A policy that never moves (action 0, 'stop'), with SB3's predict."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        observation = np.asarray(observation)
        return np.zeros(observation.shape[:-2], dtype=np.int64), None


@pytest.fixture(scope="module")
def avoid_demos(tmp_path_factory):
    data = demonstrations.record("LidarAvoid-v0", n_episodes=3, seed=0, env_kwargs=dict(n_beams=72, history=3))
    return demonstrations.save(tmp_path_factory.mktemp("demos") / "avo.npz", data)


def _small_il(**kwargs):
    env = gym.make("LidarAvoid-v0", n_beams=72, history=3)
    return HDCImitation(env, seed=0, policy_kwargs=dict(dim=512, kappa=6), **kwargs)


def test_learn_from_a_file_with_mining_and_log(avoid_demos, tmp_path):
    model = _small_il(tensorboard_log=str(tmp_path)).learn(avoid_demos, epochs=3)
    assert model.n_epochs == 3 and len(model.epoch_log) == 3
    assert all(r["epoch_samples"] < 600 for r in model.epoch_log)  # mining drops easy 'stop' samples
    assert (tmp_path / "HDCImitation_1").is_dir()
    report = model.evaluate(avoid_demos)
    assert report["confusion_matrix"].shape == (9, 9) and report["confusion_matrix"].sum() > 0
    env_kwargs = dict(n_beams=72, history=3)
    score = closed_loop_score(model, "LidarAvoid-v0", n_episodes=2, env_kwargs=env_kwargs)
    assert score["mean_length"] == score["score"]  # AVO's score is the steps survived
    # the expert stops unless an obstacle comes near: its imitation survives at least as long as
    # standing still does, scored the same way on the same episodes (a model that drove into the
    # obstacles would fall short)
    standing = closed_loop_score(_AlwaysStop(), "LidarAvoid-v0", n_episodes=2, env_kwargs=env_kwargs)
    assert 1 < standing["score"] < 300  # steps, not the return (0 or -1): caught within the 300-step limit
    assert score["score"] >= standing["score"]


def test_stop_when_unsure_on_hand_built_similarities():
    similarities = th.tensor([[0.8, 1.0, 0.0], [0.2, 1.0, 0.5], [1.0, 0.9, 0.0], [-0.5, -0.1, -0.9]])
    assert stop_when_unsure(similarities, 0, 0.0).tolist() == [1, 1, 0, 1]  # plain argmax
    assert stop_when_unsure(similarities, None, 0.5).tolist() == [1, 1, 0, 1]
    # row 0 wins by 0.2 < 0.3 * 1.0: stop; row 1 wins by 0.8; row 3 wins by 0.4 >= 0.3 * |-0.1|
    assert stop_when_unsure(similarities, 0, 0.3).tolist() == [0, 1, 0, 1]
    assert stop_when_unsure(similarities, 0, 0.9).tolist() == [0, 0, 0, 1]


def test_stop_margin_only_turns_actions_into_stop(avoid_demos):
    model = _small_il().learn(avoid_demos, epochs=1)
    obs = demonstrations.load(avoid_demos)["observations"]
    # hypervectors whose argmax varies over the samples (centred encodings of nine of them), so the
    # margin has something to turn into stop
    encodings = model.policy.encoder.encode_sequence(obs)
    centred = encodings - encodings.mean(dim=0)
    model.policy.action_hypervectors.copy_(centred[:: len(obs) // 9][:9])
    argmax = model.predict(obs)[0]
    assert np.array_equal(argmax, model.policy.q_values(model.policy.encoder.encode_sequence(obs)).argmax(dim=1).numpy())
    model.stop_margin = 0.5
    cautious = model.predict(obs)[0]
    changed = cautious != argmax
    assert np.all(cautious[changed] == 0) and changed.any() and (cautious != 0).any()
    with pytest.raises(ValueError, match="stop_margin"):
        model.stop_margin = -1.0


def test_save_load_gives_the_same_predictions(avoid_demos, tmp_path):
    model = _small_il().learn(avoid_demos, epochs=2)
    model.stop_margin = 0.2
    obs = demonstrations.load(avoid_demos)["observations"][:50]
    model.save(tmp_path / "il.zip")
    loaded = HDCImitation.load(tmp_path / "il.zip")
    assert loaded.stop_margin == 0.2
    assert np.array_equal(model.predict(obs)[0], loaded.predict(obs)[0])
    assert loaded.epoch_log == model.epoch_log
    single, _ = loaded.predict(obs[0])
    assert single.shape == ()


def test_warm_start_of_hdcq(avoid_demos):
    model = _small_il().learn(avoid_demos, epochs=2)
    env = gym.make("LidarAvoid-v0", n_beams=72, history=3)
    rl = model.to_hdcq(env, learning_starts=10, seed=0)
    assert isinstance(rl, HDCQ)
    assert th.equal(rl.policy.action_hypervectors, model.policy.action_hypervectors)
    assert th.equal(rl.policy.target_action_hypervectors, model.policy.action_hypervectors)
    assert th.equal(rl.policy.encoder.pivots, model.policy.encoder.pivots)
    obs = demonstrations.load(avoid_demos)["observations"][:20]
    assert np.array_equal(rl.predict(obs, deterministic=True)[0], model.predict(obs)[0])
    rl.learn(30)
    with pytest.raises(ValueError, match="differ"):
        model.to_hdcq(gym.make("LidarAvoid-v0", n_beams=72, history=2))


def test_demonstrations_that_do_not_fit_are_refused(avoid_demos):
    model = _small_il()
    data = demonstrations.load(avoid_demos)
    with pytest.raises(ValueError, match="the model expects"):
        model.learn((data["observations"][:, :2], data["actions"]))
    with pytest.raises(ValueError, match="accepts 0..8"):
        model.learn((data["observations"], data["actions"] + 9))
    with pytest.raises(ValueError, match=r"shape \(\d+,\)"):
        model.learn((data["observations"], data["actions"][:-1]))
    with pytest.raises(ValueError, match="a .npz path"):
        model.learn([1, 2, 3])
    with pytest.raises(ValueError, match="Discrete action"):
        HDCImitation(observation_space=spaces.Box(0, 1, (3,)), action_space=spaces.Box(0, 1, (2,)))


def test_baselines_learn_and_predict_like_sb3_policies(avoid_demos, tmp_path):
    env = gym.make("LidarAvoid-v0", n_beams=72, history=3)
    obs = demonstrations.load(avoid_demos)["observations"][:10]
    bc = BehaviorCloning(env, seed=0, net_arch=(64, 64), max_epochs=3).learn(avoid_demos)
    assert 1 <= len(bc.epoch_log) <= 3 and bc.predict(obs)[0].shape == (10,) and bc.predict(obs[0])[0].shape == ()
    bc.policy.save(str(tmp_path / "bc.zip"))  # SB3's BasePolicy.save / load
    loaded = BCPolicy.load(str(tmp_path / "bc.zip"))
    assert loaded.net_arch == (64, 64) and np.array_equal(loaded.predict(obs)[0], bc.predict(obs)[0])
    single = SinglePassHDC(env, dim=512, seed=0).learn(avoid_demos, seed=0)
    norms = single.policy.action_hypervectors.norm(dim=1)
    assert th.allclose(norms[norms > 0], th.ones_like(norms[norms > 0]))
    assert single.predict(obs)[0].shape == (10,)


def _flip_labels(labels, fraction, seed):
    flipped = labels.copy()
    flip = np.random.default_rng(seed).random(len(labels)) < fraction
    flipped[flip] = 1 - flipped[flip]
    return flipped


def test_behavior_cloning_learns_a_toy_problem_and_keeps_its_best_epoch():
    features, labels = _two_class_toy()
    test_features, test_labels = _two_class_toy(seed=1)
    noisy = _flip_labels(labels, 0.2, seed=5)  # noisy training labels: the validation loss soon rises
    bc = BehaviorCloning(
        observation_space=spaces.Box(-3, 3, (2,), np.float32),
        action_space=spaces.Discrete(2),
        net_arch=(64, 64),
        learning_rate=1e-2,
        batch_size=32,
        max_epochs=60,
        patience=3,
        validation_fraction=0.25,
        negative_action=None,
        seed=0,
        device="cpu",
    ).learn((features, noisy))
    majority = max(test_labels.mean(), 1 - test_labels.mean())
    assert majority < 0.6 and (bc.predict(test_features)[0] == test_labels).mean() >= 0.97
    # early stopping: it stopped `patience` epochs after the best one, and kept that epoch's weights
    val_losses = [record["val_loss"] for record in bc.epoch_log]
    assert len(val_losses) < 60 and bc.best_epoch == len(val_losses) - 3
    assert min(val_losses) == val_losses[bc.best_epoch - 1] < val_losses[-1] - 1e-3
    val = bc.validation_indices
    assert 0 < len(val) < len(labels)
    with th.no_grad():
        logits = bc.policy(th.as_tensor(features[val]))
        kept_loss = float(th.nn.functional.cross_entropy(logits, th.as_tensor(noisy[val])))
    assert kept_loss == pytest.approx(val_losses[bc.best_epoch - 1], rel=1e-5)


def test_single_pass_hdc_learns_a_toy_problem():
    features, labels = _two_class_toy()
    test_features, test_labels = _two_class_toy(seed=1)
    single = SinglePassHDC(
        observation_space=spaces.Box(-3, 3, (2,), np.float32), action_space=spaces.Discrete(2), dim=512, seed=0
    )
    single.learn((features, labels), seed=0)
    majority = max(test_labels.mean(), 1 - test_labels.mean())
    assert majority < 0.6 and (single.predict(test_features)[0] == test_labels).mean() >= 0.97
    # each action hypervector is the normalised bundle of the encodings of its training samples
    train, _ = split_episodes(
        as_demonstrations((features, labels), single.observation_space, single.action_space), 0.1, np.random.default_rng(0)
    )
    assert 0 < len(train) < len(labels)
    encodings = single.policy.encoder(th.as_tensor(features[train]))
    for action in (0, 1):
        bundle = encodings[th.as_tensor(labels[train] == action)].sum(dim=0)
        assert th.allclose(single.policy.action_hypervectors[action], bundle / bundle.norm(), atol=1e-5)


def test_hdc_imitation_learns_on_its_threads_and_restores_the_callers(avoid_demos, monkeypatch):
    seen = []
    original = HDCImitation._retrain

    def spy(self, *args, **kwargs):
        seen.append(th.get_num_threads())
        return original(self, *args, **kwargs)

    monkeypatch.setattr(HDCImitation, "_retrain", spy)
    callers = th.get_num_threads()
    th.set_num_threads(3)
    try:
        model = _small_il().learn(avoid_demos, epochs=2)
        assert seen == [1, 1] and th.get_num_threads() == 3
        model.predict(demonstrations.load(avoid_demos)["observations"][:2])
        assert th.get_num_threads() == 3
        assert _small_il(n_threads=None).n_threads is None
    finally:
        th.set_num_threads(callers)


def test_patience_stops_once_validation_stops_improving_and_keeps_the_best_epoch(avoid_demos):
    full = _small_il(patience=None).learn(avoid_demos, epochs=15)  # every epoch
    scores = [record["val_accuracy"] for record in full.epoch_log]
    best_epoch = int(np.argmax(scores)) + 1  # the first epoch with the best score
    patient = _small_il(patience=2).learn(avoid_demos, epochs=15)
    # it runs until two epochs pass without a better score than the best so far
    running_best, stop = -1.0, len(scores)
    for epoch, score in enumerate(scores, 1):
        if score > running_best:
            running_best, last_better = score, epoch
        elif epoch - last_better >= 2:
            stop = epoch
            break
    assert stop < len(scores) and patient.n_epochs == stop
    assert [r["val_accuracy"] for r in patient.epoch_log] == scores[:stop]  # the same epochs, then stopped
    if stop == len(scores) or best_epoch <= stop:
        assert th.equal(patient.policy.action_hypervectors, full.policy.action_hypervectors)
    with pytest.raises(ValueError, match="patience"):
        _small_il(patience=0)
