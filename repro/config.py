"""The paper's hyper-parameters in one place (Kulvicius et al., sections 2.2-2.5).

Every field says where it comes from: a section of the paper, the authors' release
(see ``../shared/paper/NOTES.md``), or our own choice where both are silent.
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
    multi_starts: tuple[tuple[int, int], ...] = ((0, 0), (0, 14), (14, 0))  # section 2.2, zero-indexed
    multi_goal: tuple[int, int] = (7, 7)  # section 2.2: {8,8} one-indexed
    dataset_seeds: tuple[tuple[int, int], ...] = (
        (10, 10),
        (15, 15),
        (20, 20),
    )  # not in the paper: our choice
    multi_seed: int = 150  # not in the paper: our choice, seed of the generated multi-path set
    released_seed_offset: int = 1000  # not in the paper: our choice, released-style sets use seed n + 1000
    mixed_seed: int = 315  # not in the paper: our choice, the 1-3 start training set (section 4 proposal)
    repredict_rounds: int = 3  # not in the paper: our choice, K of the re-prediction variant
    pair_attempts: int = 100  # not in the paper: our choice, start/goal draws per map before a new map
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
    max_epochs: int = 200  # not in the paper: our choice, a cap that early stopping normally beats
    accuracy_threshold: float = 0.5  # not in the paper: the authors' release (Keras 'accuracy')
    # --- Evaluation (section 2.5) ---------------------------------------------------------
    test_samples: int = 2000  # section 2.5: test maps per cell
    confidence: float = 0.95  # section 3: confidence interval of the mean LR
    length_tolerance: float = 1e-6  # not in the paper: our choice, L_FCN == L_A* up to rounding

    def seed_for(self, size: int) -> int:
        """The seed of the paper dataset of side ``size`` (what ``make data`` builds)."""
        return dict(self.dataset_seeds).get(size, size)


PAPER = PaperConfig()
