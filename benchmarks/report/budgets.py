"""The report's parts, its budgets (what each runs, on how many seeds) and the settings its parts share."""

from benchmarks import imitation_quality as il_bench
from benchmarks import nav2_ceiling as nav2_ceiling_bench
from benchmarks import seeds as seed_rules
from benchmarks import train_step as train_step_bench

# NAV2 twice: on one fixed map (the paper's robot had one room) and on a new map each episode
LIDAR_RL_TASKS = ["LidarAvoid-v0", "LidarTrack-v0", "LidarNav1-v0", "LidarNav2Fixed-v0", "LidarNav2-v0"]


RL_VARIANTS = ["HDCQ", "HDCQ-uniform", "DQN"]


ZOO_BUDGETS = {"CartPole-v1": 50_000, "Acrobot-v1": 100_000, "MountainCar-v0": 120_000}  # rl-zoo's n_timesteps


#: rl-zoo's published DQN scores at those budgets (its benchmark table), quoted beside ours
RL_ZOO_DQN = {"CartPole-v1": "500.0", "Acrobot-v1": "-76.6 ± 11.8", "MountainCar-v0": "-100.8 ± 9.9"}


#: Steps-to-score thresholds, fixed before the runs: the first evaluation at or above one (per seed) is "steps to score".
#: Survival tasks: steps survived of 300; navigation: the task's return (checkpoints); classic control: gymnasium's
#: reward_threshold.
THRESHOLDS = {
    "LidarAvoid-v0": 200.0,
    "LidarTrack-v0": 150.0,
    "LidarNav1-v0": 2.0,
    "LidarNav2Fixed-v0": 4.0,
    "LidarNav2-v0": 1.0,
    "CartPole-v1": 475.0,
    "Acrobot-v1": -100.0,
    "MountainCar-v0": -110.0,
}


PARTS = (
    "il",
    "il_fresh",
    "experts",
    "ablations",
    "rl",
    "nav2",
    "nav2_ceiling",
    "nav2_long",
    "efficiency",
    "robot",
    "categorical",
    "per",
    "per_sparse",
    "maps",
    "classic",
    "equal_compute",
    "acrobot_readout",
    "real_logs",
)


BUDGETS = {
    "tiny": dict(
        seeds=1,
        parts=list(PARTS),
        il_tasks=["GridNav-v0"],
        il_episodes={"GridNav-v0": 6},
        il_test_episodes={"GridNav-v0": 4},
        il_epochs=2,
        il_closed_loop=1,
        il_fresh=dict(
            tasks=["LidarAvoid-v0"],
            seeds=1,
            seed_offset=1,
            episodes={"LidarAvoid-v0": 2},
            test_episodes={"LidarAvoid-v0": 1},
            epochs=2,
            closed_loop=1,
        ),
        rl_variants=RL_VARIANTS,
        rl_steps={"LidarNav1-v0": 1_200},
        rl_evaluations={"LidarNav1-v0": 2},
        rl_eval_episodes=1,
        nav2_steps={"LidarNav2-v0": 600},
        nav2_evaluations=1,
        nav2_long_steps={"LidarNav2-v0": 600},
        nav2_long_evaluations=1,
        nav2_ceiling=dict(
            tasks=["LidarNav2-v0"],
            seeds=1,
            episodes=1,
            il_episodes=(1, 2),
            il_epochs=1,
            il_test_episodes=1,
            bc_kwargs={"max_epochs": 2},
        ),
        map_budgets=[600, 1_200],
        map_resolution=1.0,
        per_steps={"LidarNav1-v0": 1_200},
        classic={"CartPole-v1": 1_200},
        classic_eval_episodes=1,
        equal_compute=dict(tasks=["CartPole-v1"], cpu_seconds=1.0, eval_episodes=1),
        acrobot_readout=dict(dqn_steps=200, episodes=2, eval_episodes=1, label_eps=0.1),
        latency_repeats=50,
        train_step=dict(fill=500, steps=2, rounds=1),
        busy_steps=200,
        env_speed_steps=200,
        il_speed_tasks=["LidarNav2-v0"],
        il_speed_episodes={"LidarNav2-v0": 1},
        il_speed_rounds=1,
        categorical=dict(seeds=1, episodes=6, test_episodes=4, epochs=2, closed_loop=1),
        real_logs=dict(seeds=1),
        experts=dict(
            seeds=1, variants={"as demonstrated": ["LidarAvoid-v0"]}, episodes=2, test_episodes=1, epochs=1, closed_loop=1
        ),
        ablations=dict(
            seeds=1,
            epochs=1,
            dim=256,
            n_values=2,
            train_episodes=2,
            test_episodes=1,
            widths=[180],
            held_out_episodes={"train": 2, "test": 1},
            bc_kwargs={"max_epochs": 1},
            similarity=dict(kappas=[1, 10], shifts=[0, 10], n_encoders=1, n_bearings=2),
        ),
    ),
    "short": dict(
        seeds=5,
        # under 2 hours on 2 cores by each part's recorded minutes (its section's line in RESULTS.md): il 34, il_fresh
        # 7, rl 66, efficiency and robot 3, categorical and real_logs about 1 each: 112. The rest only in --budget
        # full (SHORT_LEAVES_OUT): ablations 71, nav2 with per, per_sparse and maps about 100, classic 80, equal_compute 70,
        # nav2_long 32, acrobot_readout 32, experts 23, nav2_ceiling 18 minutes
        parts=["il", "il_fresh", "rl", "efficiency", "robot", "categorical", "real_logs"],
        il_tasks=list(il_bench.TASKS),
        il_episodes=None,
        il_test_episodes=None,
        il_epochs=20,
        il_closed_loop=10,
        # the per-task settings on AVO and TRA again, on ten seeds after the report's five (about 20 min)
        il_fresh=dict(
            tasks=list(il_bench.PER_TASK_SETTINGS),
            seeds=10,
            seed_offset=5,
            episodes=None,
            test_episodes=None,
            epochs=20,
            closed_loop=10,
        ),
        # PER against uniform replay is the per part's question (at 2.5x the budget): the rl part runs HDCQ and DQN
        # HDCQ-dense: the encoder option pivot_structure="dense" (the paper's), judged against HDCQ's default permuted pivots
        rl_variants=["HDCQ", "HDCQ-dense", "DQN"],
        # the navigation tasks get twice the steps: their episodes are 2-2.7x longer (600 and 800 steps); drawn-map
        # NAV2 (every method near zero at this budget) only in --budget full
        rl_steps={
            "LidarAvoid-v0": 10_000,
            "LidarTrack-v0": 10_000,
            "LidarNav1-v0": 20_000,
            "LidarNav2Fixed-v0": 20_000,
        },
        # points per learning curve; the navigation tasks' 10-episode evaluations cost up to 8,000 steps each
        rl_evaluations={"LidarAvoid-v0": 10, "LidarTrack-v0": 10, "LidarNav1-v0": 5, "LidarNav2Fixed-v0": 5},
        rl_eval_episodes=10,
        # NAV2 at the rl part's budget, both maps: the swept fixed-map entry, drawn maps through the map curriculum
        nav2_steps={"LidarNav2Fixed-v0": 20_000, "LidarNav2-v0": 20_000},
        nav2_evaluations=5,
        # the budget lever on drawn maps: HDCQ alone at 5x (DQN's 100k-step NAV2 runs take about 40 min each here)
        nav2_long_steps={"LidarNav2-v0": 100_000},
        nav2_long_evaluations=10,
        # benchmarks/nav2_ceiling.py on the learners' evaluation episodes; the imitators on 12 and 48 rule episodes
        nav2_ceiling=dict(
            tasks=list(nav2_ceiling_bench.TASKS), seeds=5, episodes=10, il_episodes=(12, 48), il_epochs=20, il_test_episodes=4
        ),
        map_budgets=[10_000, 25_000, 50_000],
        map_resolution=0.25,
        # the paper's Fig. 6 claim (PER learns NAV2, uniform replay is slower or fails) at 2.5x the rl budget
        per_steps={"LidarNav2Fixed-v0": 50_000},
        classic=ZOO_BUDGETS,
        classic_eval_episodes=10,
        # HDCQ and DQN after the same CPU-minute of learn() each, on one thread (benchmarks/equal_compute.py): the rl
        # part's four LiDAR tasks and the classic tasks the issue names; 6 tasks x 2 learners x 10 seeds is about 70 min
        # on 2 cores, so only in --budget full
        equal_compute=dict(tasks=[*LIDAR_RL_TASKS[:4], "CartPole-v1", "Acrobot-v1"], cpu_seconds=60.0, eval_episodes=10),
        # benchmarks/acrobot_readout.py at its defaults, on the report's first seed (about 20 min)
        acrobot_readout=dict(dqn_steps=100_000, episodes=40, eval_episodes=20, label_eps=0.1),
        latency_repeats=500,
        train_step=dict(fill=train_step_bench.FILL),
        busy_steps=3_000,
        env_speed_steps=3_000,
        il_speed_tasks=None,
        il_speed_episodes=None,
        il_speed_rounds=2,
        categorical=dict(seeds=5, episodes=60, test_episodes=40, epochs=20, closed_loop=10),
        real_logs=dict(seeds=5),
        # the evidence behind the AVO expert's change, and TRA's; 3 seeds (about 20 min)
        experts=dict(
            seeds=3,
            variants={
                "as demonstrated": ["LidarAvoid-v0", "LidarTrack-v0"],
                "AVO stop-scoring expert": ["LidarAvoid-v0"],
                "TRA one person": ["LidarTrack-v0"],
                "reactive experts": ["LidarTrack-v0"],
                "TRA 12 m hall (one person)": ["LidarTrack-v0"],
                "TRA 2.5 m range (one person)": ["LidarTrack-v0"],
                "TRA 12 m hall and 2.5 m range (one person)": ["LidarTrack-v0"],
            },
            episodes=None,
            test_episodes=None,
            epochs=20,
            closed_loop=10,
        ),
        # benchmarks/ablation_sweeps.py at its defaults (3 seeds, D = 10,000; about 30 min)
        ablations=dict(seeds=3, epochs=20, dim=10_000),
    ),
}


#: the headline rows' budget: every part, and 10 seeds where the short budget takes 5, at the short budget's steps
#: (at 50,000 steps a DQN run on a navigation task takes about 10 min here: the rl part alone would take a day)
BUDGETS["full"] = {
    **BUDGETS["short"],
    "seeds": 10,
    "il_fresh": {**BUDGETS["short"]["il_fresh"], "seed_offset": 10},
    "nav2_ceiling": {**BUDGETS["short"]["nav2_ceiling"], "seeds": 10},
    "categorical": {**BUDGETS["short"]["categorical"], "seeds": 10},
    "real_logs": {**BUDGETS["short"]["real_logs"], "seeds": 10},
    "parts": list(PARTS),
}


#: the parts only ``--budget full`` runs (the short budget keeps under 2 hours on 2 cores)
SHORT_LEAVES_OUT = tuple(part for part in PARTS if part not in BUDGETS["short"]["parts"])


CLASSIC_VARIANTS = ("HDCQ", "DQN")  # the classic part's learners (--classic-variants picks some)


#: The RESULTS.md section each part writes (a part neither redone nor saved keeps its section as it stands)
PART_HEADINGS = {
    "il": "Imitation (Fig. 5a) and its ablations (Fig. 6a)",
    "il_fresh": "Imitation on fresh seeds: AVO's and TRA's per-task settings again",
    "experts": "Can the experts be imitated from the LiDAR? AVO and TRA",
    "ablations": "Where do the paper's ablations show? Sweeps and held-out bearings",
    "rl": "Reinforcement learning on the LiDAR tasks (Fig. 5b)",
    "efficiency": "Efficiency of HDC over the DNN, side by side (Fig. 5c)",
    "robot": "On the robot: the exported controller file",
    "categorical": "Categorical features: GridNav-v0 as MultiDiscrete",
    "nav2": "NAV2 at the report's budget: the swept entry, and drawn maps with a curriculum",
    "nav2_ceiling": "What NAV2 allows: hand-written policies on the learners' episodes",
    "nav2_long": "Drawn-map NAV2 at five times the budget",
    "per": "Prioritized against uniform replay on NAV2, longer budget (Fig. 6)",
    "per_sparse": "Prioritized against uniform replay without reward shaping",
    "maps": "Policy maps on fixed-map NAV2 (Fig. 6b-e)",
    "classic": "Classic control",
    "equal_compute": "HDCQ against DQN at equal compute: the same CPU-seconds on one thread",
    "acrobot_readout": "What holds HDCQ back on Acrobot: its hypervectors or its learning",
    "real_logs": "Real robots' logs and RORB's human demonstrations: the scoring parts",
}


NO_CURRICULUM = "HDCQ, no curriculum"  # the nav2 part's HDCQ runs on drawn maps without sb3_hdc.envs.curriculum.MapCurriculum


CORRIDORS = "HDCQ, corridor encoder"  # the nav2_long part's HDCQ runs with CORRIDOR_POLICY


#: the nav2_long part's other HDCQ row: the drawn-map entry with the corridor encoder (``encoder="corridors"``) in
#: place of its circular one, everything else the entry's; history and bandwidth from a 20k-step sweep on tuning
#: seeds 1 and 2 (zoo_configs/hdcq.yml, the LidarNav2-v0 entry's comment)
CORRIDOR_POLICY = dict(encoder="corridors", dim=4096, history=1, encoder_kwargs=dict(bandwidth=1.0))


NAV2_TARGET = 1.0  # the learning-quality issue's bar for NAV2: HDCQ's final return, mean over seeds


PER_REACHED = 0.8  # a variant "gets there" when its mean curve reaches this fraction of the best mean-curve value


PER_CLEARLY_FASTER = 2 / 3  # PER is "clearly faster" when it gets there in at most this fraction of uniform's steps


DEFAULT_EVALUATIONS = 10  # points per learning curve where a budget does not say


#: The evaluation protocol a saved part was made under (2: sb3_hdc.evaluation, reference rows, seeds from FIRST_SEED,
#: episode i of an evaluation from seed + i); --resume refuses parts of another one.
PROTOCOL = 2


#: parts whose budget entry sets its own seed count (the others run the budget's ``seeds``)
OWN_SEEDS = ("il_fresh", "experts", "ablations", "real_logs", "categorical", "nav2_ceiling")


#: parts that train nothing on the report's seeds (timings of seed-0 models): they spend no sealed seed
SEEDLESS = ("efficiency", "robot")


def seeds_of(budget: dict) -> list[int]:
    """
    A budget's seeds: ``budget["seeds"]`` of them from :func:`benchmarks.seeds.first_seed` ``+ budget["seed_offset"]``
    (default 0): the sealed seeds under ``--final``, tuning seeds from 0 otherwise.
    """
    return seed_rules.run_seeds(budget["seeds"], budget.get("seed_offset", 0))


def budget_of(part: dict) -> dict:
    """The budget a saved part was made with."""
    return BUDGETS[part.get("made_by", {}).get("budget", "short")]
