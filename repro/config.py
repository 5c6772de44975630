"""The paper's hyper-parameters, and our own choices, each in one frozen dataclass (sections 2.2-2.5).

``PAPER`` holds what Kulvicius et al. fix: every field cites its section, or says "not in the
paper: the authors' release" (see ``../shared/paper/NOTES.md``). ``OURS`` holds what both are
silent on and we had to choose. The names the command line offers live here too, so a module
and the CLI never disagree on them.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperConfig:
    # --- Data (section 2.2) -------------------------------------------------------------
    obstacle_probability: float = 0.6  # section 2.2: p_o, each cell i.i.d.
    min_start_goal_distance: float = 5.0  # section 2.2: minimum Euclidean start-goal distance
    samples: int = 30000  # section 2.2: samples per single-path dataset
    train_fraction: float = 26000 / 30000  # section 2.3: 26000 train
    validation_fraction: float = 2000 / 30000  # section 2.3: 2000 validation (authors' split order)
    sizes: tuple[int, ...] = (10, 15, 20)  # section 2.2: the three single-path grid sizes
    multi_size: int = 15  # section 2.2: multi-path grid size
    multi_samples: int = 1000  # section 2.2: multi-path test maps
    # section 2.2, zero-indexed, in the order of the authors' release (its 2-path outputs use the
    # first two), so "2 searched paths" means the same corners on our set and on theirs
    multi_starts: tuple[tuple[int, int], ...] = ((0, 0), (14, 0), (0, 14))
    # not in the paper: the authors' release. A*'s choice among equally short target paths (one
    # of TIE_BREAKS): their rule, read back from their outputs, trains the better networks
    # (issue 47: five runs against five, results/runs_fcn_10_released_authors.json)
    tie_break: str = "authors"
    # --- 3D (section 4: "straightforward"; the journal version and the authors' release) ------
    size_3d: int = 10  # not in the paper: the authors' release (10^3 by default, 15^3 and 20^3 options)
    column_probability_3d: float = 0.5  # not in the paper: the authors' release (a column per (row, col))
    # not in the paper: the authors' release. Its 3D start and goal are at least n / 2 apart
    min_start_goal_fraction_3d: float = 0.5
    # not in the paper: the authors' release. fcn3d_release's first four layers (the text's 64 after)
    release_3d_first_filters: tuple[int, ...] = (1024, 512, 256, 128)
    # --- Network (section 2.3) ------------------------------------------------------------
    conv_layers: int = 20  # section 2.3
    filters: int = 64  # section 2.3
    kernel_size: int = 3  # section 2.3
    dropout: float = 0.1  # section 2.3
    kernel_initializer: str = "orthogonal"  # not in the paper: the authors' release
    # --- Training (section 2.3) -----------------------------------------------------------
    batch_size: int = 64  # section 2.3
    patience: int = 10  # section 2.3: early stopping on validation accuracy
    runs: int = 5  # section 2.3: five runs, keep the best on validation accuracy
    accuracy_threshold: float = 0.5  # not in the paper: the authors' release (Keras 'accuracy')
    # --- Evaluation (section 2.5) ---------------------------------------------------------
    confidence: float = 0.95  # section 3: confidence interval of the mean LR


@dataclass(frozen=True)
class Choices:
    max_epochs: int = 200  # a cap that early stopping normally beats
    # A run backs up its weights and optimizer state this often within an epoch (partial.keras),
    # so a killed process loses at most this much of an epoch: a 10^3 3D epoch outlasts a session.
    backup_seconds: float = 600.0
    multi_seed: int = 150  # seed of the generated multi-path set
    released_seed_offset: int = 1000  # released-style sets use seed n + 1000
    mixed_seed: int = 315  # the 1-3 start training set (section 4's proposal)
    seed_3d_offset: int = 3000  # 3D sets use seed n + 3000 (repro.data.maps3d)
    pair_attempts: int = 100  # start/goal draws per map before a new map
    repredict_rounds: int = 3  # K of the re-prediction variant (section 4's proposal)
    length_tolerance: float = 1e-6  # L_FCN == L_A* up to rounding of sums of 1 and sqrt(2)
    # Not in the paper: our choice (issue 65: one default for both dimensions). A*'s tie-break
    # where nothing asks for another (the planner's fallback and comparison, the run-time tables):
    # "ours", whose paths follow the start-goal line; the datasets draw PaperConfig.tie_break.
    astar_tie_break: str = "ours"
    # Not in this paper: the journal version's abstract counts a path "near-optimal" when it is
    # less than 22% longer than the optimum (repro.paper.evaluate.evaluate_goals).
    near_optimal_ratio: float = 1.22
    # Not in the paper: our choice (issue 47). A map has a near tie when a second corridor, one
    # sharing no cell with any shortest path, is at most this much longer (repro.data.corridors).
    near_tie_ratio: float = 1.2
    calibration_maps: int = 300  # int8 calibration maps, from the model's own training split
    # Not in the paper: our choice. int8 clips each block's activations per channel at this quantile of
    # the calibration maps' (repro.nn.integer.activation_caps): their heavy tail would cost the rest
    # their resolution.
    activation_quantile: float = 0.9999
    # Not in the paper: our choice. Working memory of one forward pass per map cell. LiteRT: measured
    # peak RSS growth on 256 x 256 and 512 x 512 maps, about 2.3 KB (its float32 convolution unfolds
    # 3x3 x 64 values a cell). Keras grew by 2.1 KB a cell at 256 x 256 but exhausted 24 GB on a
    # 2000 x 2000 map, so it is budgeted as if all 20 blocks' 64 float32 channels stayed live.
    # ``plan`` refuses a map that would not fit in the memory available now.
    bytes_per_cell: tuple = (("litert", 2400), ("keras", 5200))
    memory_check_floor: int = 256 * 2**20  # a pass needing less is not checked (about 100k cells)
    # Not in the paper: our choice. plan draws a map in the terminal up to this many cells a side
    # (past it, --draw asks), and --png keeps its picture within figure_inches a side.
    draw_cells: int = 120
    figure_inches: float = 12.0
    # Not in the paper: our choice. --runtime auto runs a float file on OpenVINO in bf16 on a CPU
    # with bfloat16 units only while make parity's OpenVINO bf16 rows meet a default's bar (the
    # same paths as Keras on 99% of the maps, SR within 0.5, OP within 1): results/parity.md, on
    # an AMD EPYC Zen 4 (AVX-512 BF16), met on every shipped model. False: f32 on LiteRT there too.
    openvino_bf16_default: bool = True
    # Not in the paper: our choice (issue 67). --runtime auto plans a shipped model's map of its own
    # size with its int8 file on a CPU with VNNI (AVX-512 VNNI or AVX-VNNI) and no AMX: there a
    # 20x20 plan took 1.487 ms against 2.571 on OpenVINO bf16 (results/latency_zen5.md, Zen 5),
    # with OP within 0.2 points of float32's, one view and 8 chosen (results/int8_zen5.md); on CPUs
    # without VNNI int8 is no faster (results/latency.md, latency_zen3.md, latency_epyc.md). AMX
    # is not measured: its CPUs keep OpenVINO bf16. False: the float files everywhere.
    int8_on_vnni: bool = True
    # LiteRT's threads for make paper's batches and the 3D table: the project's reference
    # machine has 2 cores
    paper_threads: int = 2
    # Maps past the network's reach: the windows' settings are repro.core.windows.WindowsConfig,
    # passed down with each plan (not read from here); the default window side is
    # repro.core.predictor.DEFAULT_WINDOW, where a model's window is read.

    # --- The general-purpose model (repro.data.general, issue 29; not in the paper: our choices) --
    general_size: int = 20  # trained at the windows' default side (repro.core.predictor.DEFAULT_WINDOW)
    # its window tasks put the goal this close to an edge, as the windows' margin was when its
    # data was drawn; the data's own setting, so a change of the planner's margin leaves it be
    general_window_margin: int = 2
    general_seed: int = 2900  # the seed of its dataset (data/general_20.npz)
    # (share, map family): open ground to mazes, the paper's own maps and the released-style ones
    general_maps: tuple = (
        (0.10, "open"),
        (0.20, "density"),
        (0.15, "text"),
        (0.15, "released"),
        (0.15, "rooms"),
        (0.125, "maze1"),
        (0.125, "maze2"),
    )
    # (share, start/goal placement): section 2.2's, far apart, and the windows' own tasks
    general_pairs: tuple = ((0.5, "uniform"), (0.3, "far"), (0.2, "window"))

    def seed_for(self, size: int) -> int:
        """The seed of the paper dataset of side ``size`` (what ``make data`` builds): the size."""
        return size


PAPER = PaperConfig()
OURS = Choices()

# Names offered on the command line, defined once.
DIMS = (2, 3)  # map dimensions: section 2's 2D, and the 3D of the journal version and the release
# the 3D networks: the text's twenty 64-filter layers (shipped), the release's wider first four
NETWORKS_3D = ("fcn3d", "fcn3d_release")
# A*'s choice among equally short paths, the training targets' (repro.core.astar): ours, or the
# rule of the authors' release (not in the paper: read back from their outputs)
TIE_BREAKS = ("ours", "authors")
# section 2.2's i.i.d. maps, maps fitted to the authors' maps, those reweighted so their loops
# and near ties match too (repro.data.corridors), or the mixture of a general model
GENERATORS = ("text", "released", "matched", "general")
SPLITS = ("train", "validation", "test")  # section 2.3's split, in file order
PRECISIONS = ("float32", "mixed_bfloat16")  # training arithmetic; mixed_bfloat16 is our choice
VARIANTS = ("float32", "float16", "int8")  # TFLite variants of every shipped model
# ... and those also shipped resizable (batch and map size set at run time): views in one batch
RESIZABLE_VARIANTS = ("float32", "int8")
# plan: the paper's one pass, windows of the trained size (not in the paper), or by map size
MODES = ("auto", "single", "windows")
# plan and evaluate: the runtime of a .tflite file (repro.api.open_predictor states the auto rule),
# and OpenVINO's arithmetic (repro.core.openvino_runtime; not in the paper)
RUNTIMES = ("auto", "litert", "openvino")
OPENVINO_PRECISIONS = ("auto", "f32", "bf16")
# plan and evaluate: views of the map averaged (repro.core.views; not in the paper): 1 is the paper's
SYMMETRY_COUNTS = (1, 4, 8)
# how several views are read (repro.core.choose; not in the paper): the shortest legal path of the
# views' own walks and the average's (the default), or the average's walk alone
VIEW_READINGS = ("best", "mean")
# Not in the paper: our cap on --max-starts. Distinct starts at distance >= 5 from one goal get
# rare fast on a small map; past a handful, drawing them stalls.
MAX_STARTS = 5
