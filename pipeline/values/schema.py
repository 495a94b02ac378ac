"""values.schema.json, built from code.

    /usr/bin/python3 -m pipeline.values.schema           # rewrite values.schema.json
    /usr/bin/python3 -m pipeline.values.schema --check   # exit 1 if the file differs

The schema is written below as an outline, one key a line:
``name kind description [unit]``, children indented under their object.
Kinds: ``n`` number, ``i`` integer, ``s`` string, ``b`` boolean, ``o`` any
object, ``m`` a measured value ``{"mean": number, "err": number or null}``,
``m?`` measured or ``{"absent": "<reason>"}`` (``stage.name_absent``),
``enum:a,b``, ``@name`` the ``$defs`` block ``name`` (``@name?``: or
``{"absent": "<reason>"}``), ``{}`` an object whose
keys are the lines indented under it, ``X[]`` an array of X (``n?[]``: items
may be null), ``*X`` an object keyed by any name (systems, frictions, ...)
with values X, described after ``::``.  An object's keys are closed and all
required unless marked ``?name``.  A value is never null unless its
description ends with ``(null: why)``.  A line starting with ``+`` continues
the one above; ``[L]`` is the length unit (smallest grain radius), NP and NA
the two common reasons below.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

SCHEMA_FILE = Path(__file__).with_name("values.schema.json")
LEN = "length unit (smallest grain radius)"
ABBREVIATIONS = {"[1/L²]": f"[1/{LEN}²]", "[1/L]": f"[1/{LEN}]", "[L]": f"[{LEN}]",
                 "(null: NP)": "(null: no prediction for this calibration (the block's notes say why))",
                 "(null: NA)": "(null: A was not calibrated on system A)"}
TYPES = {"n": "number", "i": "integer", "s": "string", "b": "boolean", "o": "object"}
REFS = {"m": "measured", "m?": "measured_or_absent"}
NULL = re.compile(r"^(.*?) ?\(null: (.*)\)$")


def region(side, where):
    """The keys of the cos/cosh fit of one material of a system."""
    m = f"the {where}"
    return f"""
    A_{side} m amplitude A of the fit of {m}; pipeline/analysis/profile_fits.py [γ̇/γ̇_glob]
    k_{side} m wavenumber k = √|C| of {m} (error: σ_C/(2k), or the one-sigma excursion when C
      + is compatible with 0) [1/L]
    C_{side} m signed curvature C = g''/g of {m}: < 0 cos, > 0 cosh [1/L²]
    shape_{side} enum:cos,cosh the shape the fit found for {m} (sign of C)
    curvature_significance_{side} n |C|/σ_C of {m}: how far from a flat profile [–]
      + (null: σ_C unknown)
    shape_verdict_{side} @verdict cos or cosh for {m} with |C|/σ_C; not resolved below 2σ
    y_c_{side} n centre y_c of {m} (fixed at its middle) [L]
    half_width_{side} n half the thickness of {m} [L]
    r2_{side} n R² of the fit of {m} [–] (null: the fitted layers are all equal)
    chi2red_{side} n χ²/dof of the generalised least-squares fit of {m} [–]
      + (null: no degrees of freedom)
    n_fit_{side} i layers in the fit of {m}
    at_bound_{side} b the curvature of {m} ended on a bound (cos: k·half_width = π/2; cosh: 12)"""


MODELS = ("linear_calib_A", "linear_calib_all", "fluidity_calib_A", "fluidity_calib_all")

DEFS = """
measured {} a measured value
    mean n best estimate
    err n≥0 one standard error (null: unknown: fewer than two blocks or fit points, too few
      + valid Monte-Carlo draws, or inputs without an error)
absent {} a value that could not be computed
    absent s why (the notes of the enclosing block, or what failed)
measured_values {} the simulation's values a model is compared with
    mu_eff m measured μ_eff [–]
    k_lo m fitted k below [1/L]
    k_up m fitted k above [1/L]
    A_lo_over_A_up m fitted amplitude ratio [–]
critical {} I → 0 limits of one material or of the inertia sweep; copied from critical.json
      + (pipeline/analysis/stage.py: weighted line fit of the smallest-I runs,
      + pipeline/analysis/extrapolate.py)
    phi_crit m Φ_crit: intercept of Φ(I) [–]
    mu_crit m μ_crit: intercept of μ_eff(I) [–]
    sxx_syy_crit m σxx/σyy at I → 0 [–]
    szz_syy_crit m σzz/σyy at I → 0 [–]
    slope_phi m dΦ/dI of the line [–]
    slope_mu m dμ_eff/dI of the line [–]
    slope_sxx_syy m d(σxx/σyy)/dI of the line [–]
    slope_szz_syy m d(σzz/σyy)/dI of the line [–]
    friction n contact friction μ of the runs [–]
    dispersity s poly or mono
    n_fit_points i runs in the line fits
    fit_I_max n largest target I of the fitted runs [–]
    fit_inertia n[] measured I of the fitted runs [–]
    reduced_chi2 *n χ²/dof of each intercept's line fit; errors were scaled by max(1, χ²_red)
      + :: χ²/dof [–] (null: a line through 2 points has no degrees of freedom)
    excluded_ordered s[] runs left out of the fits because their Q6 history is ordered (bond
      + order Q6 above pipeline/analysis/ordering.py's ORDERED_Q6 in a frame of the window)
    excluded_near_cut s[] runs left out because their Q6 came within ORDER_MARGIN of the cut
    slope_signs {} the signs of the slopes (pipeline/analysis/stage.py slope_signs)
        slope_phi @slope_sign dΦ/dI
        slope_mu @slope_sign dμ_eff/dI
    wrong_sign_slopes s[] the slopes of the wrong sign: the series is flagged
verdict {} a yes/no answer with its significance (pipeline/analysis/verdicts.py)
    answer s the answer, or 'not resolved' below 2σ
    sigma n |value|/σ of what decides it [σ] (null: no error)
    text s the answer with its significance, e.g. 'yes (3.1σ)'
slope_sign {} the sign of a critical series' slope against the one disordered flow has
    expected enum:negative,positive dΦ/dI < 0, dμ_eff/dI > 0
    z n slope/σ in the expected direction (< 0: wrong sign) [σ] (null: no error)
    wrong_sign b the slope has the other sign (at any significance)
    verdict s 'expected sign', 'wrong sign' or 'not resolved', with the significance
drift {} the drift of a material's mean between the halves of the averaging window
  + (pipeline/analysis/steadiness.py)
    first_half n mean over the first half's frames
    second_half n mean over the second half's frames
    drift n second − first
    drift_err n its error: AR(1)-corrected standard errors of both halves
    z n drift/drift_err [σ] (null: no error)
    verdict s 'rises', 'falls' or 'not resolved', with the significance
    lag_one_correlation n lag-1 correlation of successive frames used in the errors [–]
    effective_frames n independent frames in the shorter half, n (1 − ρ)/(1 + ρ) [–]
    frames i[] frames in the first and second half
material_steadiness {} local strain and drift of one material of a system
    local_strain {} local strain accumulated in the averaging window [–]
        mean n mean γ̇/γ̇_glob of the material's fitted layers times the window's strain
        least n the same for its least-sheared layer
    drift_phi @drift? drift of the material's mean Φ
    drift_shear_rate_ratio @drift? drift of its mean γ̇/γ̇_glob
layer_error_model {} block errors of a profile against its scatter about a smooth fit
  + (pipeline/analysis/layer_errors.py)
    n_layers i layers of the material
    dof i degrees of freedom of the smooth fit
    chi2red_block n χ²/ν with the block errors (before the error model) [–]
    neighbour_correlation n lag-1 correlation of neighbouring layers (one per quantity, all
      + systems) [–]
    expected_chi2red n tr M/ν: the χ²/ν right block errors would give with that correlation [–]
    scale n factor s ≥ 1 the material's layer errors are widened by: sqrt(max(1, χ²/tr M)) [–]
    widened b s > 1
    chi2red_after n χ²/ν with the widened errors (after the error model) [–]
    block_errors_too_small @verdict whether χ² exceeds tr M: (χ² − tr M)/sqrt(2 tr M²)
material_layer_errors {} the layer error model of one material
    phi @layer_error_model Φ(y) about a quadratic in y
    shear_rate_ratio @layer_error_model γ̇(y)/γ̇_glob about the cos/cosh fit (linearised)
friction_end {} the friction-sweep run at one end of the friction range (friction.csv)
    friction n its contact friction [–]
    szz_weakening m 1 − σzz/σyy [–]
    sxx_syy m σxx/σyy [–]
    szz_syy m σzz/σyy [–]
phi_material {} Φ(y) of one material of system A
    friction n its contact friction [–]
    phi m mean Φ of its fitted layers (error: the layer error model, block errors widened to
      + the scatter and neighbouring layers correlated) [–]
    phi_crit m its Φ_crit (critical.json) [–]
    phi_minus_phi_crit m Φ − Φ_crit [–]
monte_carlo {} error propagation
    samples i draws
    seed i random seed
    err s what err means
profile {} a profile
    y n[] y [L]
    shear_rate_ratio n?[] γ̇(y)/γ̇_glob [–] (null: not finite: cosh overflow at an extreme ℓ)
fluidity_profile {} a profile of the fluidity model
    y n[] y [L]
    shear_rate_ratio n?[] γ̇/γ̇_glob = I/I_glob [–] (null: not finite at this point)
prediction {} model prediction of one system for one calibration of ℓ (Monte-Carlo errors)
    mu_eff m? predicted μ_eff = τ [–]
    k_lo m? predicted k below [1/L]
    k_up m? predicted k above [1/L]
    A_lo_over_A_up m? predicted amplitude ratio [–]
    A_lo m? predicted amplitude below (profile mean 1) [–]
    A_up m? predicted amplitude above [–]
    profile @profile predicted γ̇(y)/γ̇_glob on a fine grid (null: no ℓ to predict with)
    profile_layers @profile the prediction averaged over the measured layers
      + (null: no ℓ to predict with)
    profile_rms_deviation n rms of prediction − measurement over the layers [–]
      + (null: no prediction)
    ?shape_lo enum:cos,cosh,flat predicted shape below
    ?shape_up enum:cos,cosh,flat predicted shape above
fluidity_calibration {} one calibration of the fluidity model's amplitude A
    A m? nonlocal amplitude A (ξ = A d/sqrt|τ − μ_crit|, ℓ = A d) [–]
    systems_used s[] systems in the calibration
    valid_fraction n fraction of Monte-Carlo draws that calibrated [–]
    notes s calibration notes
    ?chi2 n χ² of the joint fit ('all' only) [–] (null: no usable system)
    ?dof i degrees of freedom ('all' only)
    ?A_at_search_bound b minimum at the edge of the A range ('all' only)
fluidity_prediction {} predictions of the fluidity model for one calibration of A
    mu_eff m? predicted μ_eff = τ [–]
    k_lo m? k below, from the profile fit applied to the predicted layer profile [1/L]
    k_up m? k above, same fit [1/L]
    A_lo_over_A_up m? amplitude ratio from the same fit [–]
    profile_chi2 m? Σ ((predicted − measured)/σ)² over the layers, marginal layer errors [–]
    profile @fluidity_profile the finite-volume solution at the cell centres (null: NP)
    profile_layers @fluidity_profile the solution averaged over the measured layers (null: NP)
    profile_layers_n i layers in profile_chi2 (null: NP)
    inertia_middle_lower n local I at the middle of the lower material [–] (null: NP)
    inertia_middle_upper n local I at the middle of the upper material [–] (null: NP)
    local_inertia_lower n I_loc(τ) of the lower material: the purely local rate at this τ
      + (0: no local flow) [–] (null: NP)
    local_inertia_upper n I_loc(τ) of the upper material [–] (null: NP)
    notes s why entries are null or absent, if they are
quantity_pull {} one quantity of one model
    prediction m? prediction
    pull n (prediction − measurement)/combined σ [–] (null: no prediction, no error on either
      + side, or the calibration's own input)
model_row {} one model for one system
    mu_eff @quantity_pull μ_eff
    k_lo @quantity_pull k_lo
    k_up @quantity_pull k_up
    A_lo_over_A_up @quantity_pull A_lo/A_up
    profile_chi2 n χ² of the layer profile [–] (null: no predicted profile)
    profile_layers i layers in the χ²
scores *{} keyed by predicted system (B, C) :: scores
    sum_pull2 n Σ pull² over the four quantities (null: no pull)
    n_quantities i quantities with a pull
    profile_chi2 n profile χ² (null: no predicted profile)
"""

VALUES = """
profile s run profile the tables come from
tables s folder of the tables read
skip_layers i layers left out of the profile fits on each side of each interface
runs {} the runs in the tables (one row per run) and provenance.json
    count i runs in the four run tables
    wall_hours n sum of their wall times [h]
    max_overlap n largest overlap seen in any run [mean diameter]
    mean_sweeps n mean over runs of the Gauss–Seidel sweeps per step [–]
    simulator_version s simulator version token of the runs
    missing_runs i runs of the profile not in the tables
    config_values *[] every distinct value of each numerics/output/drive key over the runs'
      + resolved configs (provenance.json)
    ordered_runs s[] runs of any table whose Q6 history is ordered (Q6 above ORDERED_Q6 in a
      + frame, pipeline/analysis/ordering.py)
    near_cut_runs o[] runs whose Q6 came within the margin of the cut (left out of the
      + critical fits): run folder and peak Q6
    ordered_q6 n the cut ORDERED_Q6 [–]
    near_cut_q6 n ORDERED_Q6 − ORDER_MARGIN: above it a run is near the cut [–]
materials *@critical keyed by contact friction: the short monodisperse inertia series of each
  + material :: one material
inertia_sweep @critical the μ = 0.2 polydisperse shear-rate series
inertia_runs {} runs of the inertia sweep (inertia.csv)
    n_series i series runs
    n_random i random-combination runs
normal_stress {} normal-stress differences
    inertia_sweep {} inertia sweep at I → 0
        szz_weakening m 1 − σzz/σyy at I → 0 [–]
    friction_sweep *{} keyed by dispersity :: ends of the friction sweep
        largest_friction @friction_end largest friction
        smallest_friction @friction_end smallest friction
friction_sweep_excess *{} keyed by dispersity :: μ_eff − μ_crit of the friction sweep of one
  + dispersity (pipeline/values/findings.py friction_sweep)
    by_friction *{} keyed by friction :: μ_eff − μ_crit of the friction-sweep run at one
      + material's friction
        friction n contact friction [–]
        inertia n measured I of the run [–]
        reference s the critical.json entry μ_crit is taken from
        mu_eff m μ_eff of the run (friction.csv) [–]
        mu_crit m μ_crit of the reference [–]
        excess m μ_eff − μ_crit [–]
    mean m mean excess over the frictions [–]
    slope_times_inertia m the paper's estimate: slope_mu of the inertia sweep times the median I
      + of the sweep [–]
    inertia n median measured I of the sweep [–]
poly_vs_mono *{} keyed by observable (phi, mu_eff, sxx_syy, szz_syy) :: poly minus mono at the
  + frictions both dispersities share (friction.csv)
    max_abs_difference n largest |poly − mono| [–]
    mean_difference n mean poly − mono [–]
    mean_difference_measured m the same with its error (the runs' errors) [–]
    differ @verdict whether the mean difference is resolved (|mean|/σ)
    n_common i frictions compared
friction_sweep_phi_span {} range of the friction sweep (friction.csv)
    phi_min n smallest Φ [–]
    phi_max n largest Φ [–]
    friction_min n smallest μ [–]
    friction_max n largest μ [–]
systems *{} keyed by system A, B, C :: one two-material system: systems.csv row,
  + profile_<s>.csv and its cos/cosh fits (pipeline/values/findings.py system_entry)
    friction_lower n contact friction below the interface [–]
    friction_upper n contact friction above the interface [–]
    interface n interface height y_int/Ly [fraction of Ly]
    inertia n measured global inertia number I_glob [–]
    Lx n mean box side x [L]
    Ly n mean box side y [L]
    Lz n mean box side z [L]
    mu_eff m μ_eff = −σxy/σyy of the whole cell (summary.json block errors) [–]
    phi m solid fraction of the whole cell [–]
    skip_layers i layers left out on each side of each interface
    layers_used b[] per layer of profile_<s>.csv: used in a fit
    neighbour_correlation n[] correlation of the profile noise at lags 1 and 2 layers,
      + estimated from the fit residuals and used in the fits [–]""" + region(
    "lo", "lower material [0, y_int)") + region("up", "upper material [y_int, Ly)") + """
    A_lo_over_A_up m A_lo/A_up, errors of both fits propagated [–]
    both_materials_shear @verdict the smaller amplitude of the two above zero (its A/σ_A)
    steadiness {} steady state shown, not assumed (pipeline/analysis/steadiness.py)
        window n[] strain at the start and end of the averaging window [–]
        criterion s the criterion (= steadiness_criterion)
        strong_material enum:lower,upper the material of the higher friction
        frames i frames of the layer history in the window
        lower @material_steadiness lower material
        upper @material_steadiness upper material
        state enum:steady,drifting,not_shown the criterion's answer
        verdict s the answer with the largest drift in σ, or why not shown
        flagged b not shown steady (drifting or not shown): marked in the figures
    layer_errors {} the layer error model of each material (pipeline/values/profile_checks.py)
        lower @material_layer_errors lower material
        upper @material_layer_errors upper material
    mu_crit_lower m μ_crit of the lower material (critical.json) [–]
    mu_crit_upper m μ_crit of the upper material (critical.json) [–]
    mu_eff_minus_mu_crit_lower m μ_eff − μ_crit,lower [–]
    mu_eff_minus_mu_crit_upper m μ_eff − μ_crit,upper [–]
systems_mu_eff {} μ_eff of the systems
    mean n mean over systems [–]
    spread n max − min [–]
    n i systems
steadiness_criterion s the steadiness criterion the systems are tested with
unsteady_systems s[] systems whose steadiness is flagged
profile_shapes s the fitted shapes of every system, in words, each with its significance
phi_profile_A {} solid fraction profile of system A (profile_A.csv, pipeline/values/findings.py
  + phi_profile)
    lower @phi_material lower material
    upper @phi_material upper material
    lower_minus_upper m Φ_lo − Φ_up [–]
    order_reversed @verdict the lower (weaker) material is the looser one: Φ_up − Φ_lo over its σ
naive {} local μ_eff(I) rheology applied to system A (pipeline/values/findings.py naive_picture)
    system s system
    inertia_global n I_glob [–]
    inertia_lower n I_lo = I_glob/(y_int/Ly) if only the lower material flows [–]
    tau m τ = μ_crit,lo + slope_mu,lo · I_lo [–]
    mu_crit_lower m μ_crit below [–]
    mu_crit_upper m μ_crit above [–]
    upper_flows @verdict τ > μ_crit,up: (τ − μ_crit,up)/σ
    strain_ratio_lower n γ_lo/γ_glob = Ly/y_int [–]
model {} the nonlocal model (pipeline/models/nonlocal_model.py predict, see
  + pipeline/models/NONLOCAL_MODEL.md): ℓ² g'' = (μ_crit(y) − τ) g
    model s the model equation
    diameter n grain diameter used for ℓ/d [L]
    monte_carlo @monte_carlo error propagation
    calibrations *{} keyed by the calibrating system, 'all' = every system :: one calibration of
      + the model length ℓ
        ell m? ℓ [L]
        ell_over_d m? ℓ over the grain diameter d [–]
        systems_used s[] systems whose μ_eff fixed ℓ
        valid_fraction n share of Monte-Carlo draws that gave an ℓ [–]
        notes s caveats
        ?chi2 n χ² of the least-squares ℓ (global calibration only) [–] (null: no usable system)
        ?dof i degrees of freedom of that χ²
        ?ell_at_search_bound b the best ℓ lies on the search bound
    systems *{} keyed by system :: model inputs and predictions of one system
        friction_lower n contact friction below [–]
        friction_upper n contact friction above [–]
        mu_crit_lower m μ_crit below (input) [–]
        mu_crit_upper m μ_crit above (input) [–]
        interface n y_int/Ly [–]
        Ly n cell height [L]
        measured @measured_values the simulation's values the model is compared with
        lever_rule_mu_eff m? parameter-free τ from the measured strain weights of the two
          + materials [–]
        mu_eff_window {} range of τ the model can give
            lower n smaller μ_crit [–]
            upper n thickness-weighted mean μ_crit [–]
        strain_fraction_lower n share of the strain carried by the lower material (measured
          + profile) [–] (null: no measured profile)
        prediction @prediction = prediction_calib_all
        ^prediction_calib_[A-Za-z0-9]+$ @prediction prediction with ℓ calibrated on that system
          + (or all)
        notes s why something is missing, if it is
    parameter_free *{} keyed by system: k_lo/k_up without ℓ :: k ratio
        k_ratio_model m? √((μ_eff − μ_crit,lo)/(μ_crit,up − μ_eff)) [–]
        k_ratio_measured m? fitted k_lo/k_up [–]
        notes s caveats
    notes s caveats
fluidity_model {} the steady fluidity model with the measured local rheology
  + (pipeline/models/fluidity_model.py, pipeline/models/NONLOCAL_MODEL.md §11)
    model s the model equation
    closure s closure used for the predictions ('unified')
    diameter n grain diameter d in I and ℓ = A d [L]
    n_cells i finite-volume cells over Ly
    monte_carlo @monte_carlo error propagation
    local_rheology *{} μ(I) used per friction: piecewise linear through the nodes :: one material
        inertia n[] node I (first: 0) [–] (null: no μ(I) for this friction)
        mu n[] node μ (first: μ_crit) [–] (null: no μ(I) for this friction)
        notes s pooling or fallbacks
    calibrations {} calibrations of A, keyed 'A' (system A alone) and 'all'
        A @fluidity_calibration A from system A's μ_eff alone
        all @fluidity_calibration one A for all systems (least squares in μ_eff)
    systems *{} keyed by system :: one system
        inertia_global n I_glob of the system (input) [–]
        lever_rule_mu_eff m? parameter-free τ = Σ r μ_i(I_glob r)/Σ r from the measured layer
          + profile r and the measured μ(I) [–]
        measured @measured_values the simulation's values
        notes s why the system is unusable, if it is
        prediction_calib_A @fluidity_prediction A calibrated on system A
        prediction_calib_all @fluidity_prediction one A for all systems
    inertia_dependence {} μ_eff predicted at other I_glob with A calibrated on A
        inertia {} the I_glob used
            profile n the profile's I_glob (system A) [–] (null: no system A)
            paper n the paper's I_glob (pipeline/profiles/paper.toml) [–]
              + (null: paper.toml unreadable)
            limit n I_glob → 0 stand-in: a tiny fraction of the profile's [–] (null: no system A)
        A n A used [–] (null: NA)
        mu_eff *{} keyed by system :: μ_eff at each I_glob (null: the system is unusable)
            ?profile n μ_eff at the profile's I_glob (null: NA)
            ?paper n μ_eff at the paper's I_glob (null: NA)
            ?limit n μ_eff at I_glob → 0 (null: NA)
            ?linear_model_ell_A_d n the linear model's τ at ℓ = A d (must equal 'limit') (null: NA)
    kamrin_koval_variant {} the Kamrin–Koval closure ξ²I'' = I − I_loc, A calibrated on A,
      + nominal only
        A n A of the K–K closure [–] (null: no calibration, see notes)
        mu_eff *n predicted μ_eff per system :: μ_eff [–] (null: no calibration or no steady state)
        reach {} μ_eff of the calibration system at the two ends of the A range (the closure's
          + reach)
            lower n smallest reachable μ_eff [–] (null: no calibration system)
            upper n largest reachable μ_eff [–] (null: no calibration system)
        notes s notes
    notes s input problems
model_comparison {} linear model, fluidity model, lever rule and simulation side by side
  + (pipeline/values/model_comparison.py)
    pull s definition of the pull
    systems *{} keyed by system :: one system
        measured @measured_values measured values
        lever_rule {} parameter-free lever rule
            mu_eff m? lever-rule μ_eff
            pull n pull (null: no lever-rule value or no error on either side)
        lever_rule_rate {} lever rule with the measured μ(I) (fluidity_model lever_rule_mu_eff)
            mu_eff m? rate-weighted mean of μ_i(I)
            pull n pull (null: no lever-rule value or no error on either side)
        models {} keyed by model and calibration""" + "".join(f"""
            {m} @model_row {m}""" for m in MODELS) + """
    score_calib_A {} per model: how well B and C are predicted""" + "".join(f"""
        {m} @scores {m}""" for m in MODELS) + """
    better_calib_A *{} keyed by B, C: which model (calibrated on A) predicts better :: by measure
        sum_pull2 s 'linear' or 'fluidity' by Σ pull² (null: a score is null)
        profile_chi2 s 'linear' or 'fluidity' by profile χ² (null: a score is null)
paper_comparison {} the paper's numbers beside ours
    rows *{} keyed as pipeline/values/paper_numbers.toml, in its order :: one paper number beside
      + ours (pipeline/values/paper_comparison.py); the keys after 'kind' by kind
        label s LaTeX label of the quantity
        where s where the paper states it
        unit enum:percent unit of paper, ours and delta (null: a plain number)
        paper o the paper's entry: value, err, approx, text, expect
        kind enum:number,sign,qualitative what is compared
        ?ours m? our value in the paper's unit [–]
        ?ours_text s our qualitative counterpart
        ?delta m? ours − paper; err = ours' error ⊕ the paper's (stated, or its rounding) [–]
        ?z n |delta|/err [–] (null: no error on either side)
        ?consistent b z ≤ consistent_z (null: z is null)
        ?sign_agrees b our sign is the one the paper states (at any significance)
        ?sign_verdict @verdict the sign against the paper's, 'not resolved' below 2σ from zero
        ?z_from_zero n |ours|/err [–] (null: our error is unknown)
    consistent_z n largest |Δ|/σ that counts as consistent [–]
    n_tested i rows with a numeric difference and an error
    n_consistent i of those, consistent
"""


def nullable(schema, why):
    """`schema`, or null; the reason goes into the description."""
    if why is None:
        return schema
    desc = schema.pop("description", "")
    if isinstance(schema.get("type"), str):
        out = dict(schema, type=[schema["type"], "null"])
    elif "enum" in schema:
        out = dict(schema, enum=schema["enum"] + [None])
    else:
        out = {"anyOf": [schema, {"type": "null"}]}
    out["description"] = f"{desc} (null: {why})" if desc else f"null: {why}"
    return out


def described(desc):
    """(description with the units spelt out, reason for null or None)."""
    for short, full in ABBREVIATIONS.items():
        desc = desc.replace(short, full)
    match = NULL.match(desc)
    return (match[1], match[2]) if match else (desc, None)


def node(kind, desc, children):
    """The schema of one outline line (children: its indented lines, parsed)."""
    if kind.startswith("*"):
        outer, _, inner = desc.partition(" :: ")
        return {"type": "object", "description": described(outer)[0],
                "additionalProperties": node(kind[1:], inner, children)}
    desc, why = described(desc)
    if kind == "{}":
        props = {k: v for k, (v, _) in children.items() if not k.startswith("^")}
        schema = {"type": "object", "description": desc, "properties": props,
                  "required": [k for k, (_, optional) in children.items()
                               if not optional and not k.startswith("^")],
                  "additionalProperties": False}
        patterns = {k: v for k, (v, _) in children.items() if k.startswith("^")}
        if patterns:
            schema["patternProperties"] = patterns
    elif kind.endswith("[]"):
        item = {"type": TYPES[kind[0]]} if kind[:-2] else {}
        if kind.endswith("?[]"):
            item, why = nullable(item, why), None
        schema = {"type": "array", "description": desc, **({"items": item} if item else {})}
    elif kind.startswith("@") and kind.endswith("?"):
        schema = {"oneOf": [{"$ref": f"#/$defs/{kind[1:-1]}"}, {"$ref": "#/$defs/absent"}],
                  "description": desc}
    elif kind.startswith("@") or kind in REFS:
        schema = {"$ref": f"#/$defs/{REFS.get(kind) or kind[1:]}", "description": desc}
    elif kind.startswith("enum:"):
        schema = {"enum": kind[5:].split(","), "description": desc}
    elif kind == "n≥0":
        schema = {"type": "number", "description": desc, "minimum": 0}
    else:
        schema = {"type": TYPES[kind], "description": desc}
    if not schema["description"]:
        del schema["description"]
    return nullable(schema, why)


def outline(text) -> dict:
    """{name: (schema, optional)} of the top-level lines of an outline."""
    rows = []                                    # [indent, name, kind, description]
    for line in text.splitlines():
        if not line.strip():
            continue
        if line.strip().startswith("+ "):
            rows[-1][3] += " " + line.strip()[2:]
            continue
        name, kind, *desc = line.split(None, 2)
        rows.append([len(line) - len(line.lstrip()), name, kind, desc[0] if desc else ""])

    def level(i, indent):
        out = {}
        while i < len(rows) and rows[i][0] == indent:
            _, name, kind, desc = rows[i]
            j = i + 1
            children = {}
            if j < len(rows) and rows[j][0] > indent:
                children, j = level(j, rows[j][0])
            optional = name.startswith("?")
            out[name.lstrip("?")] = (node(kind, desc, children), optional)
            i = j
        if i < len(rows) and rows[i][0] > indent:
            raise ValueError(f"schema outline: bad indentation at {rows[i][1]}")
        return out, i

    tree, _ = level(0, rows[0][0])
    return tree


def build() -> dict:
    defs = {k: v for k, (v, _) in outline(DEFS).items()}
    defs["measured_or_absent"] = {"description": "a measured value, or absent with the reason",
                                  "oneOf": [{"$ref": "#/$defs/measured"},
                                            {"$ref": "#/$defs/absent"}]}
    top = node("{}", "values.json (schema built by pipeline/values/schema.py)", outline(VALUES))
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": "https://granular-shear.invalid/values.schema.json",
            "title": "values.json: every number of the figures and the write-up",
            "$defs": defs, **top}


def text() -> str:
    return json.dumps(build(), indent=1, ensure_ascii=False) + "\n"


def validate(values: dict) -> None:
    """jsonschema.ValidationError if `values` does not follow values.schema.json."""
    import jsonschema
    jsonschema.validate(values, json.loads(SCHEMA_FILE.read_text()),
                        cls=jsonschema.Draft202012Validator)


def violation(error) -> str:
    """One line for a jsonschema.ValidationError: where, and what is wrong."""
    message = " ".join(error.message.split())
    return f"{error.json_path}: {message[:200]}{' ...' if len(message) > 200 else ''}"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv not in ([], ["--check"]):
        print("usage: python3 -m pipeline.values.schema [--check]", file=sys.stderr)
        return 2
    if argv == ["--check"]:
        if SCHEMA_FILE.read_text() != text():
            print(f"{SCHEMA_FILE} is not what pipeline/values/schema.py builds: "
                  "run python3 -m pipeline.values.schema", file=sys.stderr)
            return 1
        return 0
    SCHEMA_FILE.write_text(text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
