"""The worked examples of seed 001 (Kazerooni, 1985): inputs and printed results.

Inputs (inertia matrices, Jacobians, target impedances, actuator bandwidths) are the
numbers the seed gives; they are in the seed's units (lbf, ft, s) and are used unit-free.
``printed`` holds the seed's printed outputs, with its misprints corrected (each noted
where it is corrected, with the check that shows it). They are used only as the reference
column of comparisons: the library never copies them into a result.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "APPENDIX_B",
    "CHAPTER_7",
    "EXAMPLE_6_1",
    "EXAMPLE_6_2",
    "AppendixBExample",
    "Chapter7Example",
    "DesignCase",
    "example_6_1_inertia_and_jacobian",
]


@dataclass(frozen=True)
class DesignCase:
    """One design case of chapter 6.

    Attributes
    ----------
    name : str
        "6.1 case 1", ...
    M, Jc : ndarray
        Inertia matrix and Jacobian at the configuration, as printed.
    actuator_bandwidths : ndarray or None
        λ_ai in rad/s; ``None`` for fast actuators (app. C).
    J, C, K : ndarray
        Target impedance.
    alpha : float or None
        Actuator pole scaling (closed-loop actuator poles at -α λ_ai).
    force_free : bool
        Whether the seed computed J from eq. 5.41 (then ``J`` is the rounded print of it and
        the design uses the unrounded J = Jc⁻ᵀ M Jc⁻¹, which reproduces the printed Λ and V).
    printed : dict
        Printed results (Λ, V, U, G, Gd, ...), misprints corrected.
    """

    name: str
    M: NDArray
    Jc: NDArray
    actuator_bandwidths: NDArray | None
    J: NDArray
    C: NDArray
    K: NDArray
    alpha: float | None
    force_free: bool = False
    printed: dict[str, NDArray] = field(default_factory=dict)


def example_6_1_inertia_and_jacobian() -> tuple[NDArray, NDArray]:
    """M(Θ₀) and Jc of the two-link arm of Example 6.1, from its physical data.

    Returns
    -------
    M, Jc : ndarray
        2x2 inertia matrix (lbf·ft·s²) and Jacobian (ft/rad) at θ₁ = 30°, θ₂ = 45°.
    """
    dm2 = 0.7464 / 32.2
    dx1, dx2 = 1.0, 0.91667
    i1, i2 = 0.00403, 0.0074381
    dl2 = 0.34375
    th1, th2 = np.deg2rad(30.0), np.deg2rad(45.0)
    m12 = dm2 * dx1 * dl2 * np.cos(th2 - th1)
    M = np.array([[i1 + dm2 * dx1**2, m12], [m12, i2]])
    Jc = np.array(
        [[-dx1 * np.sin(th1), -dx2 * np.sin(th2)], [dx1 * np.cos(th1), dx2 * np.cos(th2)]]
    )
    return M, Jc


_M_61 = np.array([[2.7210e-02, 7.6967e-03], [7.6967e-03, 7.4381e-03]])
_JC_61 = np.array([[-5.0000e-01, -6.4818e-01], [8.6603e-01, 6.4818e-01]])
_K_61 = np.diag([0.615, 12.3])
_C_61 = np.diag([7.9965e-02, 1.2388])
_J_61 = np.diag([2.4725e-03, 2.9670e-02])
_K_61_CASE2 = np.diag([0.61538, 12.308])
_J_61_CASE2 = np.array([[1.4869e-01, 1.3925e-01], [1.3925e-01, 1.4750e-01]])
_C_61_CASE2 = np.array([[0.55, 0.9], [1.40, 2.5]])

EXAMPLE_6_1: dict[str, DesignCase] = {
    "case 1": DesignCase(
        name="6.1 case 1",
        M=_M_61,
        Jc=_JC_61,
        actuator_bandwidths=np.array([8.0, 10.0]),
        J=_J_61,
        C=_C_61,
        K=_K_61,
        alpha=5.0,
        printed={
            "A_manipulator_block": np.array([[5.1959e01, -5.3766e01], [-5.3766e01, 1.9008e02]]),
            "Lambda": np.array([-12.621, -19.72, -16.294, -25.459]),
            "V": np.array(
                [
                    [2.7321, 2.7321, 2.7321, 2.7321],
                    [-3.6502, -3.6502, -2.1075, -2.1075],
                    [-34.4812, -53.8768, -44.5150, -69.5547],
                    [46.0696, 71.9837, 34.3382, 53.6535],
                ]
            ),
            "actuator_poles": np.array([-40.0, -50.0]),
            # U[3, 5] is printed -1.2890; it is -1.2990. The actuator columns have no free
            # scale (U₂₂ = I, eq. 5.23) and their row 3 is s_i x row 1 (eq. 5.24):
            # -40 x 3.2475e-2 = -1.2990 (the other entries obey the rule to the printed digits).
            "U": np.array(
                [
                    [2.7321, 2.7321, 2.7321, 2.7321, 3.2475e-02, -2.1506e-02],
                    [-3.6502, -3.6502, -2.1075, -2.1075, -3.3604e-02, 7.6031e-02],
                    [-34.4812, -53.8768, -44.5150, -69.5547, -1.2990, 1.0753],
                    [46.0696, 71.9837, 34.3382, 53.6535, 1.3441, -3.8016],
                    [7.3663, 17.9840, 15.4295, 37.6697, 1.0, 0.0],
                    [-0.9753, -2.3812, 1.4209, 3.4690, 0.0, 1.0],
                ]
            ),
            "G": np.array(
                [
                    [70.2275, 36.2133, 8.0851, 3.5328, 8.6901, 3.4930],
                    [13.9391, 12.4491, 1.7793, 1.6355, 0.0786, 7.6573],
                ]
            ),
            "Gd": np.array([[104.0860, -1.2679], [-6.3087, -4.7171]]),
            # G_t(s) printed as DC gain / ((s/p1 + 1)(s/p2 + 1)) per diagonal entry.
            "Gt_dc": np.array([1.6250, 0.0812]),
        },
    ),
    "case 2": DesignCase(
        name="6.1 case 2",
        M=_M_61,
        Jc=_JC_61,
        actuator_bandwidths=np.array([8.0, 10.0]),
        J=_J_61_CASE2,
        C=_C_61_CASE2,
        K=_K_61_CASE2,
        alpha=100.0,
        force_free=True,
        printed={
            "J": _J_61_CASE2,
            "Lambda": np.array([-26.062, -20.427, -1.2812, -4.3664]),
            # V[3, 1] is printed 18.3259 in V and 18.8259 in U (whose first 4x4 block the
            # seed says is V); λ₂ V[1, 1] = -20.427 x -0.9216 = 18.826 confirms U's value.
            "V": np.array(
                [
                    [-0.6205, -0.8052, 19.0481, 6.0533],
                    [-1.0641, -0.9216, -23.9070, -6.5449],
                    [16.1711, 16.4487, -24.4041, -26.4311],
                    [27.7331, 18.8259, 30.6292, 28.5777],
                ]
            ),
        },
    ),
    "case 3": DesignCase(
        name="6.1 case 3",
        M=_M_61,
        Jc=_JC_61,
        actuator_bandwidths=None,
        J=_J_61,
        C=_C_61,
        # The text says 0.01538 lbf/ft in X, but the case uses case 1's target (the printed
        # G and G_d match K = 0.615).
        K=_K_61,
        alpha=None,
        printed={
            "Lambda": np.array([-12.621, -19.720, -16.294, -25.459]),
            "G": np.array(
                [
                    [15.1237, 8.1663, 1.3537, 0.6035],
                    [2.6847, 2.4269, 0.2925, 0.2732],
                ]
            ),
            "Gd": np.array([[19.2034, 1.0928], [-1.8282, -0.4678]]),
        },
    ),
    "case 4": DesignCase(
        name="6.1 case 4",
        M=_M_61,
        Jc=_JC_61,
        actuator_bandwidths=None,
        J=_J_61_CASE2,
        C=_C_61_CASE2,
        K=_K_61_CASE2,
        alpha=None,
        force_free=True,
        printed={
            "G": np.array(
                [
                    [9.3846, 7.1083, 1.0166, 0.5040],
                    [7.1083, 5.4295, 0.6227, 0.3151],
                ]
            ),
            "Gd": np.zeros((2, 2)),
        },
    ),
}

_M_62 = np.array([[1.5030e-01, 0.0], [0.0, 8.1000e-02]])
_JC_62 = np.array([[-4.2853e-01, 6.2646e-01], [5.1070e-01, 2.2801e-01]])
_K_62 = np.diag([0.615, 50.0])

EXAMPLE_6_2: dict[str, DesignCase] = {
    "case 1": DesignCase(
        name="6.2 case 1",
        M=_M_62,
        Jc=_JC_62,
        actuator_bandwidths=np.array([12.8, 16.0]),
        J=np.diag([4.9451e-03, 2.4107e-01]),
        C=np.diag([1.1309e-01, 7.1172]),
        K=_K_62,
        alpha=3.0,
        printed={
            "A_manipulator_block": np.array([6.6534, 12.346]),
            # The third eigenvalue is -11.521 (printed without its sign in S).
            "Lambda": np.array([-8.9244, -13.944, -11.521, -18.0021]),
            "V": np.array(
                [
                    [-0.5460, -0.5460, 1.5000, 1.5000],
                    [1.2228, 1.2228, 1.0261, 1.0261],
                    [4.8723, 7.6130, -17.2820, -27.0031],
                    [-10.9128, -17.0513, -11.8216, -18.4712],
                ]
            ),
            "actuator_poles": np.array([-38.4, -48.0]),
            # U[1, 5] is 5.3584e-3 (printed "5.3584D-00"; U₂₂ = I fixes its scale).
            "U": np.array(
                [
                    [-0.5460, -0.5460, 1.5000, 1.5000, 4.5121e-03, 0.0],
                    [1.2228, 1.2228, 1.0261, 1.0261, 0.0, 5.3584e-03],
                    [4.8723, 7.6130, -17.2820, -27.0031, -1.7326e-01, 0.0],
                    [-10.9128, -17.0513, -11.8216, -18.4712, 0.0, -2.5720e-01],
                    [-6.5354, -15.9555, 29.9264, 73.0625, 1.0, 0.0],
                    [7.8886, 19.2593, 11.0322, 26.9341, 0.0, 1.0],
                ]
            ),
            "G": np.array(
                [
                    [84.2459, 11.7245, 14.7614, 1.1806, 4.1775, 0.2408],
                    [12.0022, 35.2393, 1.2800, 6.6925, 0.1676, 3.5325],
                ]
            ),
            "Gd": np.array([[-49.3760, 0.0689], [56.6071, -0.0359]]),
            "Gt_dc": np.array([1.62501, 0.02]),
            # Elemental zeros of Jc G_cl(s), printed as factors (s/z + 1) or s; entry (2,1)
            # is printed as 1.17e-3 s (…): its slope at s = 0.
            "JcGcl_zeros_11": np.array([-1520.0, -40.4]),
            "JcGcl_zeros_12": np.array([0.0, -86.7]),
            "JcGcl_zeros_21": np.array([0.0, -1423.9]),
            "JcGcl_zeros_22": np.array([-71.55, -44.95]),
            "JcGcl_slope_21": np.array([1.17e-3]),
        },
    ),
    "case 2": DesignCase(
        name="6.2 case 2",
        M=_M_62,
        Jc=_JC_62,
        actuator_bandwidths=np.array([12.8, 16.0]),
        J=np.diag([1.2363e-03, 6.0268e-02]),
        C=np.diag([5.6544e-02, 3.5586]),
        K=_K_62,
        alpha=3.0,
        printed={},
    ),
}


@dataclass(frozen=True)
class AppendixBExample:
    """The damping-matrix example at the end of appendix B."""

    J: NDArray
    K: NDArray
    zeta: NDArray
    printed: dict[str, NDArray]


APPENDIX_B = AppendixBExample(
    J=np.array([[0.0368, 0.0343], [0.0343, 0.0509]]),
    K=np.diag([0.06, 0.6]),
    zeta=np.array([1.2, 1.2]),
    printed={
        "R": np.array([[4.7696, -7.0931], [0.4666, 7.2500]]),
        "RtKR": np.diag([1.4956, 34.5564]),
        "C": np.array([[0.1096, 0.0833], [0.0833, 0.3264]]),
        "eigenvalues": np.array([-10.9535, -0.6563, -2.2787, -3.1548]),
    },
)


@dataclass(frozen=True)
class Chapter7Example:
    """The loop-transfer-recovery example of section 7.6."""

    A: NDArray
    B: NDArray
    C: NDArray
    G: NDArray
    printed: dict[str, NDArray]
    #: Rows of Table 7-I: (μ₃, μ₄) -> (zeros of K(s), eigenvalues of K(s)).
    table_7_1: dict[tuple[float, float], tuple[NDArray, NDArray]]


CHAPTER_7 = Chapter7Example(
    A=np.array(
        [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]
    ),
    B=np.array([[0.0, 0.0], [0.0, 0.0], [76.0, -105.0], [-105.0, 280.0]]),
    C=np.array([[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 4.0]]),
    G=np.array([[4.7234, 3.4265, 0.9923, 0.6631], [1.1497, 0.8579, 0.2633, 0.1952]]),
    printed={
        "state_feedback_poles": np.array([-19.35, -1.76, -5.57, -6.12]),
        "zeros": np.array([-1.0, -0.25]),
        "w": np.array([[1.0, 0.0], [0.0, 1.0]]),
        "v_finite": np.array([[-1.0, 0.0, 0.0, 0.0], [0.0, -4.0, 0.0, 0.0]]),
        "v_infinite": np.array([[-0.0333, 0.0, -0.0322, 0.0], [0.0, -0.0278, 0.0, -0.1103]]),
        # H[3, 1] is 9 (printed 0.9: with 0.9, -36 is not an eigenvalue of A - HC).
        "H": np.array([[1.0, 0.0], [0.0, 0.25], [30.0, 0.0], [0.0, 9.0]]),
        "loop_zeros": np.array([-4.3270, -1.3675]),
    },
    # "mu_2 = -25" in the first row is -0.25 (the plant zero, as in the other rows).
    table_7_1={
        (-10.0, -12.0): (
            np.array([-2.8097, -1.2652]),
            np.array([-30.5672, -24.2387, -1.0, -0.25]),
        ),
        (-30.0, -36.0): (
            np.array([-3.6734, -1.3311]),
            np.array([-49.4030 + 10.4478j, -49.4030 - 10.4478j, -1.0, -0.25]),
        ),
        (-90.0, -108.0): (
            np.array([-4.0855, -1.3551]),
            np.array([-115.40 + 20.46j, -115.40 - 20.46j, -1.0, -0.25]),
        ),
    },
)
