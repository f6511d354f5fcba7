"""The built-in scenarios, by name."""

from __future__ import annotations

import math

from .model import Scenario
from .sections import Bounds, DesignSettings, Disturbance, Gains, Simulation, System
from .spatial import Motion, PathSpec, Region

__all__ = [
    "paper_simulation", "paper_experiment", "mocap_rectangle", "two_zones", "carrier",
    "convoy", "double_gyre_drift", "rotating_current", "double_gyre", "BUILTIN_SCENARIOS",
]


def paper_simulation() -> Scenario:
    """Section VII of the paper: dbar = 0.06 sqrt(3), V_M = 0.2025, V_T = 1e-4, 30 s."""
    return Scenario(name="paper-simulation")


def paper_experiment() -> Scenario:
    """Section VIII of the paper (Parrot Bebop 2.0, single integrator, high-gain observer).

    The paper gives no initial condition: we start at rest near the centre of ``F`` at 1 m
    altitude with a 5 cm estimate error in each planar axis. The disturbance is a drift like
    the simulation's: each component uniform on ``[0, 0.0175]``, so ``dbar = 0.035``. The
    minimum stable duration ``alpha`` (Remark 2, not given) is 1 s, so that the reference
    stays within a quadcopter's reach when ``V`` is already below ``V_T``.
    """
    return Scenario(
        name="paper-experiment",
        system=System(dim=4, drift="zero", A=0.0, position=(0, 1), x0=(0.0, 0.0, 1.0, 0.0),
                      xhat0=(0.05, -0.05, 1.0, 0.0)),
        disturbance=Disturbance(kind="uniform", low=0.0, high=0.0175),
        gains=Gains(k1=0.4, k2=0.6, observer="high-gain", eps=0.1),
        bounds=Bounds(V_M=0.2025, V_T=0.0049, method="single-integrator"),
        region=Region(center=(0.0, 0.0), radius=1.0),
        path=PathSpec(center=(0.0, 0.0), radius=1.5, rate=math.pi / 15, phase=0.0,
                      others=(1.0, 0.0)),
        design=DesignSettings(partition=(0.4, 0.2, 0.4), cushion=0.9, alpha=1.0, exit_depth=0.3,
                              cycles=8),
        simulation=Simulation(duration=185.0, dt=2e-3, seed=0, runs=3),
    )


def mocap_rectangle() -> Scenario:
    """A rounded-rectangle motion-capture volume (3 x 2 m, corners of 0.3 m) and a closed
    waypoint route around it at 1.2 m/s; the simulation's vehicle, gains and bounds.
    """
    return Scenario(
        name="mocap-rectangle",
        system=System(x0=(0.1, 0.2, 0.0), xhat0=(0.2, 0.3, 0.3)),
        region=Region(kind="rectangle", center=(0.0, 0.0), size=(3.0, 2.0),
                      corner_radius=0.3),
        path=PathSpec(kind="waypoints", points=((-2.6, -2.0), (2.6, -2.0), (2.6, 2.0),
                                                (-2.6, 2.0)), speed=1.2, closed=True,
                      deviation=1.1,      # a round loop through 4 points, 1.03 m off them
                      others="heading"),
        design=DesignSettings(partition=(0.3, 0.4, 0.3), cushion=0.9, alpha=0.1,
                              exit_depth=0.0, cycles=6),
        simulation=Simulation(duration=30.0, dt=1e-3, seed=0, runs=5),
    )


def two_zones() -> Scenario:
    """Two disjoint feedback zones (a disk and a rotated ellipse) inside the lobes of a
    lemniscate of Bernoulli that passes around both; the simulation's vehicle and bounds.
    """
    return Scenario(
        name="two-zones",
        # the reference's start x_d(0) (the anchor at the cushion, heading along the path),
        # the estimate 0.1 m off on each position component: from the old start, heading 0
        # against the path's pi/2 (||e1(0)|| = 1.288), no design certifies a plan
        system=System(x0=(-1.97, 0.0, math.pi / 2), xhat0=(-1.87, 0.1, math.pi / 2)),
        region=(Region(kind="disk", center=(-2.1, 0.0), radius=0.55),
                Region(kind="ellipse", center=(2.1, 0.0), semi_axes=(0.6, 0.45),
                       angle=0.3)),
        path=PathSpec(kind="lemniscate", center=(0.0, 0.0), half_width=3.4, rate=0.25,
                      phase=0.0, angle=0.0, others="heading"),
        bounds=Bounds(V_M=0.045, V_T=1e-4, method="paper"),
        design=DesignSettings(partition=(0.3, 0.4, 0.3), cushion=0.42, alpha=0.1,
                              exit_depth=0.0, cycles=6),
        simulation=Simulation(duration=30.0, dt=1e-3, seed=0, runs=5),
    )


def carrier() -> Scenario:
    """A ground robot's camera footprint, a disk of 1 m, whose centre orbits the origin on a
    circle of 1.5 m at 0.2 rad/s (0.3 m/s); the path a circle of 3.5 m about the orbit's
    centre at pi/9 rad/s (1.22 m/s, the paper-simulation's speed), 1 m from the footprint at
    every time. The simulation's vehicle, gains and bounds, started in the footprint, where it
    is at ``t = 0`` (its centre at ``(1.5, 0)``).
    """
    return Scenario(
        name="carrier",
        system=System(x0=(1.6, 0.2, 0.0), xhat0=(1.7, 0.3, math.pi / 6)),
        region=Region(kind="disk", center=(0.0, 0.0), radius=1.0,
                      motion=Motion(kind="circle", radius=1.5, rate=0.2)),
        path=PathSpec(center=(0.0, 0.0), radius=3.5, rate=math.pi / 9, phase=0.0,
                      others="polar-angle"),
    )


def convoy() -> Scenario:
    """A rounded rectangle (3 x 2 m, corners of 0.3 m: a vehicle's deck) translating at
    0.25 m/s along x, with ``mocap-rectangle``'s closed waypoint route around it at 1.2 m/s
    written in its frame (``path.frame = "region"``): the route travels with it. The
    simulation's vehicle, gains and bounds.
    """
    return Scenario(
        name="convoy",
        system=System(x0=(0.1, 0.2, 0.0), xhat0=(0.2, 0.3, 0.3)),
        region=Region(kind="rectangle", center=(0.0, 0.0), size=(3.0, 2.0),
                      corner_radius=0.3, motion=Motion(kind="linear", velocity=(0.25, 0.0))),
        path=PathSpec(kind="waypoints", points=((-2.6, -2.0), (2.6, -2.0), (2.6, 2.0),
                                                (-2.6, 2.0)), speed=1.2, closed=True,
                      deviation=1.1,      # a round loop through 4 points, 1.03 m off them
                      others="heading", frame="region"),
        design=DesignSettings(partition=(0.3, 0.4, 0.3), cushion=0.9, alpha=0.1,
                              exit_depth=0.0, cycles=6),
    )


def double_gyre_drift() -> tuple[str, str, str]:
    """The classic time-varying double gyre (Shadden, Lekien, Marsden 2005), scaled to gyres
    ``L`` metres wide, as expressions in the parameters ``amp`` (the classic ``A``), ``eps``,
    ``omega``, ``L``: ``psi = amp L sin(pi phi(x1/L, t)) sin(pi x2/L)/pi``,
    ``phi(X, t) = a X^2 + (1 - 2a) X``, ``a = eps sin(omega t)``; ``f = (-dpsi/dx2, dpsi/dx1,
    0)`` (the third component, the heading, does not drift), speeds up to ``pi amp``.
    Incompressible; at ``t = 0`` the Jacobian at a gyre's centre is a rotation at rate
    ``pi^2 amp / L`` and at the corner ``(L, 0)`` a saddle of that rate.
    """
    a = "(eps * sin(omega * t))"
    phi = f"({a} * (x1 / L) ** 2 + (1 - 2 * {a}) * (x1 / L))"
    dphi = f"(2 * {a} * (x1 / L) + 1 - 2 * {a})"
    return (f"-pi * amp * sin(pi * {phi}) * cos(pi * x2 / L)",
            f"pi * amp * cos(pi * {phi}) * sin(pi * x2 / L) * {dphi}",
            "0")


def rotating_current() -> Scenario:
    """The simulation's vehicle in a solid-body rotation about the buoy at the origin,
    ``f = omega e3 x (x - x0)`` in the plane (``omega = 0.4`` rad/s): ``c = omega`` and
    ``mu = 0`` (declared, checked by sampling); the tight bounds grow with ``mu``
    (``bounds.growth = "one-sided"``).
    """
    return Scenario(
        name="rotating-current",
        system=System(drift="expression", A=0.0, f=("-omega * x2", "omega * x1", "0"),
                      parameters={"omega": 0.4}, lipschitz=0.4, mu=0.0),
        bounds=Bounds(growth="one-sided"),
    )


def double_gyre() -> Scenario:
    """An underwater vehicle in the time-varying double gyre, feedback near a buoy between the
    gyres: ``amp = 0.2`` (m/s, speeds up to ``pi amp``), ``eps = 0.25``, ``omega = 2 pi/10``
    rad/s, gyres 4 m wide over ``[0, 8] x [0, 4]``; feedback in a disk of 1 m around the buoy at
    the domain's centre ``(4, 2)``; the path a circle of 2 m about it, through both gyres'
    centres. The vehicle starts at the buoy with a fix of 5 cm and
    0.1 rad. ``c`` and ``mu`` estimated by sampling.
    """
    return Scenario(
        name="double-gyre",
        system=System(drift="expression", A=0.0, f=double_gyre_drift(),
                      parameters={"amp": 0.2, "eps": 0.25, "omega": 2 * math.pi / 10,
                                  "L": 4.0},
                      x0=(4.0, 2.0, 0.0), xhat0=(4.05, 2.05, 0.1)),
        bounds=Bounds(growth="one-sided"),
        region=Region(center=(4.0, 2.0), radius=1.0),
        path=PathSpec(center=(4.0, 2.0), radius=2.0),
    )


BUILTIN_SCENARIOS = {"paper-simulation": paper_simulation, "paper-experiment": paper_experiment,
                     "mocap-rectangle": mocap_rectangle, "two-zones": two_zones,
                     "rotating-current": rotating_current, "double-gyre": double_gyre,
                     "carrier": carrier, "convoy": convoy}
"""The built-in scenarios by name: a function that builds each (``load_scenario(name)`` calls
it; ``optimize --list-scenarios`` lists them, ``optimize NAME --show-scenario`` prints one)."""
