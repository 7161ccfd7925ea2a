"""Loads and model campaigns: discrete gusts, maneuvers, continuous turbulence and linear-model
families over flight conditions and mass cases, run on a Dask cluster.

A campaign is a grid of cases, each a pure function of (mass case, flight condition,
analysis) computed by :func:`run_case`:

``gust``
    Trim, then the nonlinear march through a 1-cos gust (:class:`flexbeam.DiscreteGust`, a
    travelling field reaching each aerodynamic station at its own time) of gradient length H
    (the gust is 2 H long) and design velocity U_ds = U_ref F_g (H / 107 m)^(1/6)
    (CS-25.341(a); U_ref optionally EAS) or a fixed amplitude, up, down, left or right; the
    run lasts until the gust has passed the aircraft plus ``settle_s``.  Records the trim
    value, maximum and minimum (with their times) and the history of every monitored load.
``linear``
    Trim, stability (the ``n_modes`` slowest roots) and a linear model
    (:func:`flexbeam.linearize`, saved as ``models/<case>.npz``: the same signal names for
    every condition; the descriptor states are flexbeam's unknowns, the same for every
    condition of a mass case), and with ``[turbulence]`` the RMS of every load per unit
    vertical gust intensity (A-bar) and its characteristic frequency N0 under the von Karman
    and Dryden spectra (:mod:`flexbeam.campaign.gusts`), integrating |H(j w)|^2 Phi(w) with H
    from the model's ``wind_down_m_s`` input (uniform vertical wind).  An unstable pole that
    the vertical gust excites leaves the statistics out (a warning; the model is still saved);
    one it does not excite (a symmetric aircraft's slow Dutch roll) does not matter.
``maneuver``, ``checked_pitch``, ``roll``
    The maneuver load cases of :mod:`flexbeam.campaign.maneuvers`: the trim of a steady pull-up
    or push-over at each load factor (CS-25.337's limits, or the user's) and of each turn, with
    its loads; CS-25.331(c)(2)'s checked pitch maneuver through the nonlinear march, nose up to
    the positive limit and nose down to 0 g, its control history scaled (or held) as the rule
    says; roll-axis steps from level flight and from a pull-up at 2/3 of the positive limit
    (rolling pull-outs, CS-25.349(a)).  Their loads enter ``envelope.csv`` beside the gust
    cases'.
``montecarlo``
    Trim, then a long nonlinear march in Dryden turbulence (filtered white noise, exact
    sampling, a fixed seed) as a uniform vertical wind: the time-domain A-bar of every load,
    to check the spectral one (``turbulence.csv`` gives its expected statistical error).

A clamped aircraft file (a wing in a wind tunnel) starts each gust and Monte Carlo march from
the static aeroelastic equilibrium in the tunnel flow at the condition's airspeed and density
(:func:`flexbeam.solve_static`) instead of a trim; the tunnel flow carries the gust field past
the wing, and a wind input is a gust added to that flow.  Its ``linear`` cases are skipped with
the reason (a warning in ``summary.json``): stability, linear models and turbulence spectra
linearise about a trim (``flexbeam flutter`` gives a clamped wing's roots).  Its default loads
leave out the load factor and pitch rate (the root does not move).

Campaign file (TOML; strict keys, errors name the file and the key; paths relative to it)::

    [campaign]
    name = "Flying wing gust loads"
    aircraft = "../flying_wing.toml"
    description = "..."                   # optional

    [[mass_cases]]                        # optional; default one case "nominal"
    name = "payload_10kg"
    aircraft = "other.toml"               # optional, default the campaign's
    point_masses_kg = { payload = 10.0 }  # optional: masses of named point masses

    [conditions]                          # the grid: every density x every airspeed
    airspeed_m_s = [18.0, 20.0, 22.0]     # true airspeed
    altitude_m = [20000.0]                # ISA, geometric; or density_kg_m3 = [...]
    flight_path_angle_rad = 0.0           # optional (default the aircraft file's)

    [gusts]                               # optional
    gradient_lengths_m = [9.0, 58.0, 107.0]   # or count = 10 (evenly from 9 to 107 m)
    U_ref_m_s = 1.0                       # with F_g; or amplitude_m_s = 1.0 (every H)
    F_g = 1.0
    equivalent_airspeed = true            # U_ref is EAS (default; converted to true)
    directions = ["up", "down"]           # also "left", "right"
    dt_s = 0.02                           # time step of the march
    settle_s = 2.0                        # simulated time after the gust has passed

    [turbulence]                          # optional
    spectra = ["von_karman", "dryden"]
    scale_length_m = 762.0
    frequency_min_rad_s = 1e-3            # integration range and points
    frequency_max_rad_s = 100.0
    n_frequencies = 400
    [turbulence.monte_carlo]              # optional time-domain check (Dryden)
    duration_s = 300.0
    dt_s = 0.02
    intensity_m_s = 0.1
    discard_s = 30.0                      # start transient left out (default 10 %)
    seed = 1

    [linear_models]                       # optional
    save = true                           # write models/<case>.npz (default true)
    inputs = ["flap_rad", "thrust_motor_N", "wind_down_m_s"]   # default controls, thrust, winds
    n_modes = 8                           # roots recorded per condition

    [maneuvers]                           # optional
    load_factors = [2.5, 0.0]             # pull-ups / push-overs (the instant at the bottom);
                                          # default "cs25": CS-25.337's n+ (from the weight) and -1
    bank_angles_rad = [0.3]               # steady coordinated turns
    zero_sideslip_turns = false           # true: the turns at zero sideslip (their rate solved)
    checked_pitch = true                  # CS-25.331(c)(2), nose up (to the largest load factor) and down (0 g)
    maneuvering_speed_m_s = 20.0          # V_A (default: the lowest airspeed of the conditions)
    checked_pitch_omega_rad_s = 3.0       # optional; default the short period's frequency
    rolls_rad = [0.05]                    # roll-axis steps from level flight and from a rolling pull-out
    roll_duration_s = 3.0
    dt_s = 0.01                           # time step of the marches

    [loads]                               # optional
    members = ["wing"]                    # default loads of these members (default: all)
    signals = ["root_M2_wing_Nm", "load_factor"]   # or exactly these loads

Monitored loads (:mod:`flexbeam.campaign.loads`; signal names of :mod:`flexbeam.system.signals`):
per member root bending ``root_M2_<m>_Nm``, torsion ``root_M1_<m>_Nm``, shear
``root_F3_<m>_N`` and tip deflection ``tip_dz_<m>_m``; ``load_factor``; pitch rate
``q_rad_s``.

Outputs in the results directory: ``cases/<case>.json`` (written as each case completes),
``models/<case>.npz`` and ``models/family.json``, ``envelope.csv`` (per load the maximum and
minimum over the gust and maneuver cases, the cases giving them and their kinds),
``turbulence.csv``, ``summary.json``
(``{"cases": N, "completed": N, "failed": [{"case": ..., "reason": ...}], "warnings": [...],
"left_range": [...], ...}``; a warning: an extreme at the end of a gust run, turbulence
statistics left out or truncated, a time-domain run leaving its aerodynamic model's range),
``validity.csv`` (per gust and Monte Carlo case and surface: the largest |alpha|, the range its
airfoil data describe, when a strip first left it, the largest |sideslip|; each case's JSON holds
the same under ``validity``, :mod:`flexbeam.timedomain.validity`; ``left_range`` lists the cases),
``envelope.png`` and ``correlated_loads.png`` (gusts), ``maneuver_envelope.png`` (maneuvers).

Execution (:func:`run_campaign`): in this process, on any ``concurrent.futures`` executor or
on a Dask cluster (``flexbeam campaign FILE --out DIR --local N`` or ``--scheduler
tcp://host:8786``).  Rerunning skips the cases whose result exists with the same fingerprint;
a failing case is recorded with its reason; a worker that dies has its cases rerun by the
scheduler.
"""
from .cases import Case, expand, run_case
from .executor import dask_client
from .gusts import DrydenFilter, design_gust_velocity, gradient_lengths, spectrum
from .run import CampaignResult, run_campaign
from .spec import CampaignSpec, Condition, GustSpec, MassCase, TurbulenceSpec, load_campaign

__all__ = ["CampaignResult", "CampaignSpec", "Case", "Condition", "DrydenFilter", "GustSpec", "MassCase",
           "TurbulenceSpec", "dask_client", "design_gust_velocity", "expand", "gradient_lengths",
           "load_campaign", "run_campaign", "run_case", "spectrum"]
