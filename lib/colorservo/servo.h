/* colorservo — the two-phase per-axis visual servo (paper sections 3.1–3.4).
 *
 * Physical signals (one servo per axis; pan shown, tilt is the same with β):
 *   y(k)  = α(k), degrees: the target's angle off the optical axis from eq. 16–17
 *           (camera.h), + right (pan) / + up (tilt). The goal is y → 0 (centred).
 *   u(k)  = degrees: the axis motion commanded over the next frame period T, i.e. a
 *           rate command u/T in deg/s. It is sent either as a velocity command
 *           (rate = u/T) or as an absolute setpoint s(k) = s(k−1) + u(k) (the
 *           integrated command, clamped to the angle limits); the identification
 *           learns whichever plant the head presents.
 *   pose  = the axis angle: measured (head feedback) when given, else the integrated
 *           command s(k).
 * The plant seen by the servo (head servo + camera + target) is identified online as
 * the ARX model of ident.h (eq. 23–34). Since y = θ_t − pose, the input→output
 * dynamics u → y are those of u → −pose; the identifier is fed z(k) = −(pose(k) −
 * anchor) (anchor re-set every 10° as an identification gap, see below), which has the same ARX
 * parameters without the target's motion in the equation error — identifying on y in
 * closed loop was measured to wander (the PI makes u and y collinear and the target
 * motion biases â). Without head feedback the pose is the integrated command, and
 * the identification yields the ideal head (a pure integrator). The target's own motion is a disturbance of
 * this plant (Fig. 11); its absolute angle θ_t = pose + y is tracked by a constant-
 * velocity Kalman filter (kalman.h; state [θ_t, ω_t]) — "the target movement is
 * estimated in real-time" (section 3.1).
 *
 * Phase 1 — initialisation (3.2): rate = ω̂_t + PI(e) (control.h: kp·e + ki·∫e,
 *   anti-windup; e = y, or the Smith error of "Loop delay"; the target-rate term only
 *   with pi_feedforward and a settled measured pose, see "Ramp and acceleration
 *   following") + an optional pseudo-random binary probing signal (`excitation`, deg/s, off by
 *   default) while the identifier collects (u, z) and the observers train.
 * Phase 2 — observer-based full-state feedback (3.4): once at least init_frames frames
 *   have passed and the identification has CONVERGED (ident.h criterion):
 *     x̂(k)   = Kalman current observer on the identified canonical model, input
 *              u_fb(k − d_m) (u_fb = u − u_ff, the part of the command not spent
 *              following the target), output y (eq. 35–36)
 *     K(k)   = α − â(k) for the desired poles (eq. 37–45, control.h)
 *     x̃(k)   = x̂(k + d_m − 1 | k), the observer state run forward over the d_m − 1
 *              feedback commands still in flight (x̃ = x̂ for d_m = 1)
 *     u(k)   = −K(k)·x̃(k) + u_ff(k),  u_ff = ω̂_t·T  (target-rate feed-forward;
 *              disable with feedforward = false for plain eq. 37)
 *   d_m = 1 (the default, see "Delay-aware phase 2") is the paper's model exactly.
 *   Phase 2 also needs persistent excitation (min_excitation). (A bound on K, as an
 *   entry condition or clamped in phase 2, was tried: on the simulated pass-by it let
 *   the pan axis enter phase 2 at a bad moment and run away; not kept.)
 *
 * Switch and fall-back (issue 3: in about 1 run of 4 of the main job the pan axis in
 *   phase 2 commanded the wrong sign at the full rate limit and lost the ball; the
 *   identification had jumped to a model with a tiny or inverted input gain — once by
 *   a re-referencing artefact, once after a feed-forward kick — and the observer,
 *   y = [c0 c1]·x̂, turned that gain into a huge or inverted state. The pole-placement
 *   gain K = α − â (eq. 45) does not involve c, so nothing in K showed it, and the
 *   identification's own divergence test could not fire: every clamped sample is a
 *   gap, so at the rate limit the bad model was frozen while the head ran away).
 *   Phase 2 is ENTERED when all of these hold:
 *     - at least init_frames frames since reset, the target seen this frame;
 *     - the identification CONVERGED (ident.h) and the observer runs on a sane model;
 *     - the model is PLAUSIBLE: its ramp gain −cs_arx_ramp_gain(â, 10 frames) — the
 *       share of a commanded motion the model says the head delivers, whose physical
 *       value is known: u is the commanded axis motion, so ≈ 1 less the head's lag,
 *       and positive (the actuator's sign) — lies in [min_ramp_gain, max_ramp_gain]
 *       (main job, phase 2 of the runs that kept the ball: median 1.0–1.4, 5–95 %
 *       0.7–2.0; the models that ran away: 0.05–0.4, or < 0);
 *     - persistent excitation (min_excitation);
 *     - with require_pose, the pose measured this frame and the 14 before it (a
 *       change of pose source re-references the target estimator; see below);
 *     - the loop delay in use ≤ the phase-2 gate (see "The gate");
 *     - no hold-off running (after an IMPLAUSIBLE or RUNAWAY fall-back: init_frames
 *       frames of PI first, doubled for each phase-2 stint in a row that ended so, up
 *       to 16 × init_frames; a stint of 5 s clears the count). A head whose
 *       dynamics the identified model does not capture (setpoint steps, a delay that
 *       varies by a frame) so spends ever less time in a phase 2 that loses to the PI.
 *   Phase 2 FALLS BACK to phase 1 at once, checked every frame (in this order):
 *     LOST         the target lost for more than lost_frames frames;
 *     POSE         (require_pose) the pose is not measured this frame;
 *     MODEL        the identification is no longer CONVERGED or the model not sane;
 *     IMPLAUSIBLE  the current model fails the ramp-gain check (re-validated every
 *                  frame, since the identification keeps adapting in phase 2);
 *     DELAY        the delay in use exceeds the gate + 1 frame (see "The gate");
 *     RUNAWAY      for diverge_frames consecutive frames |y| grew, |y| ≥ diverge_min,
 *                  and the previous command was clamped or its feedback part u − u_ff
 *                  pointed away from the target (u_fb·y < 0): the loop is diverging
 *                  whatever the model says (3 frames = 0.1 s; in the failing runs |y|
 *                  then grew by ~1° a frame).
 *   The PI integrator is then preconditioned on the estimated target
 *   rate ω̂_t (the rate that keeps the target centred), not on the last phase-2
 *   command, so an oscillating feedback does not hand its swing over to the PI.
 *   In either phase, a loss longer than lost_frames starts the loop over from rest:
 *   the target estimator re-initialises and the PI integrator is cleared (it held
 *   the target rate of before the loss; wound up against a limit it would turn the
 *   head away from a target found again on the other side).
 * Loop delay (phase 1; delay.h). Under load the delay from a command to its measured
 *   effect grew to ~6 frames in the main job and the PI (kp 5, ki 6) swung: for a
 *   rate-commanded (integrating) head L(s) = (kp·s + ki)·e^(−sθ)/s², crossover
 *   ω_c ≈ kp, phase margin
 *     PM = 90° − atan(ki/(kp·ω_c)) − ω_c·θ ≈ 90° − atan(ki/kp²) − kp·θ
 *   (θ in s, the angle in rad): with θ = 6/30 s, PM ≈ 90 − 13.5 − 57 = 19.5°.
 *   Per axis, d̂ = the dead time estimated from the commands and the measured pose
 *   (delay.h; taken as the delay in use once its confidence ≥ delay_min_conf, before
 *   that nominal_delay; without a measured pose the estimator gets a gap; a stale
 *   pose (pose_stale) or a clamped command gives it no sample, cs_delay_push — an
 *   extrapolated report moves on at its old rate whatever is commanded, and under
 *   load it read as a confident 0-frame delay in the main job). Then:
 *   - Smith-predictor error (delay_comp): the PI regulates the error expected when
 *     the command given now takes effect,
 *       e = y + ω̂_t·d̂·T − Σ_{j=1}^{d̂} u(k−j)
 *     (the target's own motion over d̂ frames, less the commanded motion still in
 *     flight, the last term fractional for a fractional d̂): for an integrating head
 *     whose pose follows the commands d̂ frames late this removes e^(−sθ) from the
 *     characteristic equation. Without the ω̂_t term the loop would settle on a lag of
 *     ω_t·d̂·T behind a moving target.
 *   - Gain schedule (pi_phase_margin > 0): the PI runs on kp' = s·kp, ki' = s²·ki
 *     (the PI zero ki'/kp' moves with ω_c ≈ kp', so atan(ki/kp²) is unchanged) with
 *       s = min(1, (90° − atan(ki/kp²) − PM_min) / (kp·θ)),   θ = (d_u + ½)·T
 *     in rad/s·s, where d_u is the delay the compensation leaves: d̂ without it, at
 *     most 1 frame with it (its ±1-frame error), + ½ frame for the zero-order hold
 *     (a command held over the frame acts, on average, half a frame late). So the
 *     configured kp, ki are the maximum; at 30 fps the defaults are reduced only when
 *     the uncompensated delay exceeds 2.8 frames (s = 1 up to θ = 0.55 rad / kp);
 *     θ is in seconds, so at 10 fps the same delay in frames is 3× the time and s
 *     smaller. (The hold was reckoned a whole frame before; bench/loop at 5 / 10 /
 *     15 fps on the simulator's head, RMS % of width: 6.52 / 2.59 / 1.54 → 4.74 /
 *     1.88 / 1.28.)
 *   Measured on the plant (tests/control/servo.c, pass-by, latency 1/3/6/8 frames):
 *   fixed gains RMS 1.07/1.04/5.24 deg/lost the ball; with both: 1.12/1.13/1.25/1.64.
 *   Main job (8 seeds, two runs at a time, the old and this servo side by side): RMS
 *   4.1–17.8 px before, 3.7–7.0 px after, never lost; under heavier load (load
 *   average 8–9 on 2 cores) the old servo lost the ball in 7 of 8 runs. There d̂ read
 *   4–6 frames for pan, so phase 2 is entered less often than before.
 *   (Those figures are from before the PI feed-forward; with it, 0.35 / 0.33 / 0.67 /
 *   1.26 deg.) Phase 2's one-frame model (the c0 tap of ident.h) swung at 4 frames of
 *   latency; phase 2 is entered only with the delay in use ≤ the gate (4 frames at
 *   30 fps; d̂ reads ~0.5 frame late, see delay.h: 4 admits latency 3, not 4) and
 *   falls back (DELAY) when it exceeds the gate + 1; see "Delay-aware phase 2".
 * Delay-aware phase 2. The ARX model of ident.h has one frame of dead time; a longer
 *   loop delay is given to it as d_m frames of input delay: the identifier pairs z(k)
 *   with u(k − d_m), u(k − d_m − 1) (a sample is a gap when the command u(k − d_m)
 *   was clamped), the observer's input is u_fb(k − d_m), and the control acts on x̃
 *   above: with ξ(k) = x(k + d_m − 1), ξ(k+1) = A·ξ(k) + B·u_fb(k), so eq. 37–45 place
 *   the poles of the delayed loop on ξ (a finite-spectrum-assignment predictor).
 *   The RUNAWAY test judges the feedback command d_m frames old (the one whose effect
 *   y shows now). d_m = round((1 − s)·d̂ − 1), s = min(1, T / (1/15 s)) the share of
 *   the delay the model's two poles absorb (a half at 30 fps: d̂/2 − 1, as measured
 *   below; a quarter at 60 fps; all of it at 15 fps and below), at least 1 and at
 *   most round(gate/2 − 1) with the gate of "The gate" below (so 1, the paper's model,
 *   at the default gate up to 30 fps; up to 3 at 60 fps), with hysteresis (it moves
 *   when the wanted value is more than 0.75 frame from d_m); a change
 *   of d_m restarts the identification (a model for another dead time), so phase 2
 *   ends (MODEL). About half the delay, not all of it: on the pass-by with the gate
 *   opened (latency 6 / 8), d_m fixed from the start, phase 2's RMS from its switch was, for d_m = 1 … 6, 0.97 / 0.65 / 0.62 / 0.68 /
 *   0.71 / 0.76 deg (latency 6) and 0.96 / 0.87 / 0.78 / 0.86 / 0.92 / 0.96 deg
 *   (latency 8): the model's two poles absorb part of the delay, and a longer
 *   open-loop prediction amplifies the model's error (measured before the PI
 *   feed-forward; tests/control/servo.c test_delay_phase2_gate has the current
 *   figures). phase2_delay_model = false keeps d_m = 1 whatever the delay.
 *   The gate. Measured on the pass-by (latency 1 / 3 / 6 / 8 frames, gate opened to
 *   9, RMS pan error from the first frame of phase 2): delay-aware phase 2 0.06 /
 *   0.14 / 0.29 / 0.33 deg (d_m 1 / 1 / 2 / 3), the one-frame model 0.06 / 0.14 /
 *   0.41 / 0.54 deg, the compensated PI (with its feed-forward) alone 0.11 / 0.21 /
 *   0.06 / 0.03 deg over the same frames. The delay in the model helps phase 2, but
 *   at 6 and 8 frames the PI is better still, so the gate is 4 frames at 30 fps by
 *   default (up to CS_SERVO_MAX_PHASE2_DELAY = 10 may be set), and so d_m = 1 by
 *   default at 30 fps.
 *   Per second, not per frame (issue 13): the gate is max(max_phase2_delay,
 *   phase2_delay_time / T) frames (default 0 and 4/30 s: 4 frames at 30 fps, 8 at
 *   60, 2 at 15, 1.33 at 10), since the same head's delay is twice the frames at
 *   60 fps and a third at 10. (Until session 17 max_phase2_delay was 4, so the gate
 *   stayed 4 frames below 30 fps, 0.4 s at 10 fps: over seeds 1–8 of bench/loop
 *   phase 2 then lost to the PI on the heads with 120–150 ms of delay at 10–15 fps,
 *   blind b-so-z0.6 at 10 / 15 fps 5 / 5 of 8 seeds at the goal, abs-so-z1 at 10 fps
 *   4; with the gate in seconds 8 / 8 and 8; runs at the goal 428 → 432 of 520
 *   tuning, 223 → 231 of 320 blind; 30 and 60 fps unchanged.) With the frame gate
 *   and the 30 fps share (d_m = 1 at d̂ ≈ 4) the 60 fps model came out with a pole at
 *   1 and a spurious one at −0.3 in place of the head's lag (lag80: â1 −0.68, â0
 *   −0.32) and phase 2 swung at 1.5 Hz; bench/loop --true-pose at 60 fps, RMS % of
 *   width before / after / PI alone: sim-default 0.82 / 0.22 / 0.28, lag80 0.79 / 0.27
 *   / 0.27, so-z0.3 1.35 / 0.34 / 0.31, abs-lag 0.93 / 0.30 / 0.33 (d_m = d̂ − 1
 *   measured a little better at 60 fps but lost to the PI on the pass-by at 30 fps,
 *   latency 3, gate 9: 0.20 vs 0.04 deg). Unchanged at 5–30 fps.
 * Ramp and acceleration following (the main job's steady ~−5 px pan offset). With the
 *   PI alone the integrator holds the target rate: the loop (PI + integrating head)
 *   is of type 2, which follows a ramp without error but leaves a constant target
 *   acceleration θ̈ a steady error e = θ̈/ki (Ka = ki). The main job's ball swings in
 *   azimuth (±18.4°, period 16 s: θ̈ up to A·ω² = 2.8 deg/s², towards the centre), so
 *   around each end of the swing y sat at 2.8/6 = 0.47° ≈ 4.5 px (at f = 554 px) on
 *   the far side, for seconds — not a ramp-following error (the error did not change
 *   sign with the direction of motion but with the side), not the delay
 *   compensation (e ≈ y there: ω̂_t and the motion in flight ≈ 0) and not the centroid
 *   (the measured centre matched the true one within 0.1 px). Fix: the target-rate
 *   feed-forward in phase 1, rate = ω̂_t + PI(e): the integrator carries only ω̂_t's
 *   lag, which is constant under a constant acceleration, so e → 0 (test
 *   test_acceleration_offset, latency 4 frames: mean error at the end of the swing
 *   0.49 → 0.07 deg; RMS over 30 s of the swing 0.38 → 0.05 deg).
 *   Used only with a measured pose settled for 15 frames (as phase 2's require_pose:
 *   from the integrated command ω̂_t feeds the command back; measured: RMS 6.8 deg
 *   without pose feedback); switching it on or off moves ω̂_t into or out of the
 *   integrator (bumpless), and a fall-back preloads the integrator with the PI part.
 *   Main job, 8 seeds side by side with the old servo (the mean true pan error at
 *   the ends of the swing, |azimuth| > 15°): −2.1…−5.1 px before, −0.2…+1.6 px after.
 *   Not fixed: phase 2 has no integrator and its u_ff = ω̂_t·T acts a loop delay late,
 *   so it keeps a smaller offset of the same kind (seed 1: +2…+4 px around the end of
 *   a swing while in phase 2); the overall RMS of the main job under load moved within
 *   its run-to-run spread (mean of 8 seeds 6.4 → 6.8 px in one paired round, 8.7 →
 *   6.4 and 7.7 → 4.9 px in two others, never lost).
 * Phase 2 integral (p2_ki). The state feedback has no integrator and its feed-forward
 *   u_ff = ω̂_t·T acts a loop delay late, so a target that accelerates (the end of a
 *   swing) leaves phase 2 a steady offset the PI's integrator removes; phase 2 then
 *   measured worse than PI alone. So phase 2 adds rate += p2_ki·∫y dt (from its
 *   entry, at most half max_rate), in per-second units: the same at any frame rate.
 *   bench/loop, sim-default at 10 / 15 / 30 fps, RMS % of width from 2 s: without
 *   0.66 / 0.49 / 0.38, p2_ki 2: 0.53 / 0.45 / 0.27, p2_ki 3: 0.49 / 0.43 / 0.30 (PI
 *   alone 0.42 / 0.39 / 0.36); p2_ki 6 swung at 30 fps (0.83), and 3 cost the
 *   pass-by of tests/control/servo.c at 3 frames of latency (0.13 → 0.18 deg).
 *   p2_ki is the gain at 30 fps; at a frame period T the gain is
 *   p2_ki·(30 T)^0.75 (4.6 at 10 fps, 3.4 at 15, 1.2 at 60): at 10 fps the delay and
 *   the feed-forward's lag are larger parts of the motion a frame, and one gain for
 *   all rates left phase 2 up to 0.09 % of the width worse than PI alone in nine
 *   tuning and held-out cells at 10 and 15 fps (bench/loop; with (30 T)^0.75 two, by
 *   0.01; the exponent 1, the same gain per frame: dead150 at 10 fps 0.96 against
 *   PI's 0.80).
 * Speed-table gain (gain_learn). A Pelco-style head delivers a rate that is a
 *   non-linear function of the speed code (head.h CS_HEAD_TABLE_PELCO: a quarter of
 *   the commanded rate near 0, 1.75× at full speed); a head slower than max_rate
 *   clips. The feed-forward ω̂_t then delivers another rate than ω̂_t, and near zero
 *   speed (the ends of a swing, a slow tilt) the loop gain collapses. Per axis the
 *   servo learns g(|r|) = delivered / commanded rate in 8 bins of |r| over
 *   [0, max_rate]: between two fresh measured poses m frames apart, if the commands
 *   that moved the head (the delay in use back, over those m frames and 0.1 s —
 *   at least one frame — before) stayed within 30 % of their mean r (|r| ≥ 5 % of max_rate, none
 *   clamped), the bin of r moves by 0.2 of the way to Δpose / (r·m·T) (clamped to
 *   [0.2, 2]), and only while the head's own rate over those m frames is within
 *   30 % of r of its mean rate over the 0.1 s before (steady state: a head still
 *   closing on r reads as a low gain; without this check the PI below, on
 *   tests/control/servo.c's pass-by with 6 frames of latency, peaked at 5.95° instead
 *   of 2.8°). Fresh poses 0.25 s or more apart (sparse replies, over which the
 *   commands are seldom that steady) give a least-squares sample instead: with
 *   φ_b = Σ_j o_j·w_b(r_j)·r_j·T over the commands in effect between the two poses
 *   (o_j the share of the interval each was in effect, the delay in use back, as a
 *   fraction; w_b the map's interpolation weights, so g·φ is the motion the map
 *   predicts; none clamped, mean |r| ≥ 5 % of max_rate), the map is a Gaussian
 *   estimate (the state of a kalman.h filter, A = I, C = φ): prior mean 1 with sd
 *   0.5, neighbouring bins correlated (a smooth table, correlation length 1.5 bins),
 *   each sample a Kalman step for Δpose = g·φ + v, v's variance the poses' error
 *   (0.05°), their timing error (0.02 s at the mean rate) and what a lagging head or
 *   a delay off by a frame moves between the commands ((0.1 s + T) × the spread of
 *   the rates over the interval and a frame either side); each bin's variance grows
 *   by 0.01² a sample (a table that changes), bins clamped to [0.2, 2]. A sample so
 *   moves the bins it is sure of and their neighbours, the bins it barely touches
 *   stay where they were. (Before, the normalised LMS step g ← g + 0.2·(Δpose −
 *   g·φ)·φ/|φ|², the commands aligned to the delay rounded: bench/loop pelco-2hz at 5 / 10 / 15 / 30 / 60 fps, RMS % of
 *   width 2.98 / 2.77 / 1.61 / 1.23 / 0.91 → 2.71 / 2.06 / 1.19 / 0.88 / 0.69; the
 *   blind heads polled at 2.5–4 Hz gained too, c-pelco-3hz 3.18 / 2.34 / 1.67 / 1.59
 *   / 0.89 → 2.92 / 2.00 / 1.38 / 0.72 / 0.61; no head polled faster moved. With the
 *   true table from the start pelco-2hz gives 1.48 / 1.15 / 0.83 / 0.71 / 0.64: the
 *   rest is the first seconds' learning.) Shorter intervals stay on the steady rule:
 *   at 5 fps with a reply every frame (0.2 s) the least-squares sample diverged on
 *   several heads (the LMS step; the Kalman step on them: pelco-int at 5 fps 3.14 →
 *   1.63, but dead150 1.96 → 4.35 and so-z0.5-q0.1 at 60 fps 0.75 → 21.9, a delay
 *   estimate that never confirms 0.1 s of dead time; with a wider variance while
 *   the delay is unconfirmed and no sample across a reversal, 2.29 / 2.70 / 13.1).
 *   Phase 1 works in delivered rates: v = ω̂_t + PI(e)
 *   (the PI's window [lo, hi] mapped to lo·g(lo), hi·g(hi)) is the rate the head is
 *   to move at, and the command is the r with r·g(r) = v (three fixed-point steps,
 *   linear between bin centres), so the PI's loop gain is the same at every speed
 *   (near zero the table's gain is a quarter: the PI had a quarter of its gain at
 *   the ends of a swing). Phase 2's feed-forward is mapped the same way; the
 *   identification is unchanged (it sees the head as it is). Not with
 *   position_commands. bench/loop, pelco-int at 5 / 10 / 15 / 30 / 60 fps, RMS % of
 *   width: 4.21 / 2.53 / 2.71 / 2.94 / 2.73 without the map, 4.32 / 1.96 / 1.70 /
 *   1.27 / 1.37 with it on the feed-forward only, 3.46 / 1.78 / 1.34 / 1.06 / 0.96 in
 *   delivered rates; linear heads within ±0.05.
 * Target estimator and pose age. θ_t = pose + y is a measurement of the target's
 *   angle as good as the pose. A pose moved on from a report pose_age seconds old
 *   (pose.h) is off by about pose_rate_sigma·pose_age (the rate error of the
 *   extrapolation), so every frame with a valid pose corrects the target estimator
 *   with the measurement variance
 *     R = target_r + (pose_rate_sigma·pose_age)²
 *   — with replies slower than frames (2–8 Hz at 15–60 fps) the estimator otherwise
 *   learned the target's rate once per reply and lagged it at the ends of a swing.
 *   A fresh pose keeps R = target_r; without pose_age (0) a stale pose does not
 *   correct it. bench/loop, RMS % of width at 5 / 10 / 15 / 30 / 60 fps, stale poses
 *   left out → in (pose_rate_sigma 3; 10 and 30 measured worse, abs-so-z1 at 30 fps
 *   1.43 and 1.73 %): pelco-2hz 5.54 / 3.84 / 2.44 / 2.10 / 2.31 → 3.76 / 3.45 / 2.00 /
 *   1.63 / 1.15, abs-so-z1 2.85 / 2.17 / 1.30 / 1.83 / 2.42 → 2.85 / 1.81 / 1.36 /
 *   1.08 / 1.13, so-z0.5-q0.1 1.58 → 1.50 at 10 fps; pelco-int at 30 / 60 fps 1.03 /
 *   0.94 → 1.15 / 1.09.
 * Identification output re-referencing: when the pose is more than 10° from the
 *   anchor, the anchor moves to the pose and the identifier gets a gap (2 samples).
 *   A shift of the history alone put (1 + â1 + â0)·10° of error into one NLMS update
 *   (the estimate is not an exact integrator). cs_ident_shift is now exact with the
 *   bias tap (ident.h), but measured as the re-reference (2026-12-25) it lets phase 2
 *   in at 5 fps, where it is 0.01–0.02 % of the width behind PI alone: bench/loop
 *   over seeds 1–8, runs at the goal 432 → 400 of 520 (10 fps gains: abs-lag 0 → 6
 *   seeds, lag80 1 → 5; 5 fps loses: sim-default, abs-lag, rate+50 8 → 1), blind
 *   231 → 227; with phase 2 also refused while ωn·T > 1 (5 fps), 438 and 232 but
 *   15–30 fps worse (steps20 at 15 fps 7 → 1 seeds, mean RMS 0.881 → 0.883 %). So
 *   the gap stays, and with it phase 2's absence at 5 fps (each re-reference, every
 *   few frames there, restarts the identifier's history).
 * Pose source: a change between measured and integrated pose is a gap for the
 *   identification, and the target estimator keeps ω̂_t but takes θ_t afresh (the two
 *   sources differ by the head's lag: the jump read as a target rate gave −37 deg/s
 *   feed-forward kicks on entering phase 2).
 * Samples whose command was clamped by a rate or angle limit are not used for the
 *   identification (the head did not do what u says: the model would learn the
 *   saturation; a one-frame spike at max_rate corrupted the tilt model that way).
 * Target lost: phase 1 commands rate 0 (integrator frozen); phase 2 coasts on u_ff for
 *   coast_frames frames, then rate 0.
 * Limit-cycle guard (cycle_guard). A head whose gain or delay is not what the servo
 *   assumes (a non-linear speed table, a top speed below head-max-rate, a dead time
 *   the delay estimate misses) can hold the loop in a limit cycle: the rate command
 *   swings from one side to the other, often at the rate limit, while the error
 *   grows — with the Smith predictor subtracting in-flight motion the head never
 *   delivered, the command then points away from the target every other frame. The
 *   swing s(k) = rate(k) − r̄(k) (r̄: the rate low-passed over 0.5 s) is watched;
 *   cycle_crossings sign changes of s with |s| ≥ cycle_amp·max_rate within
 *   cycle_window seconds are a limit cycle. Then (an event): the guard level rises by
 *   one (at most 3), the Smith compensation is off while the level is ≥ 1 (the PI
 *   regulates y itself: it no longer subtracts motion the head may not have made),
 *   and its target-rate feed-forward is low-passed over at least 0.2 s (ω̂_t comes
 *   from pose + y: a pose estimate that follows the swinging commands faster than the
 *   head does feeds the swing back through ω̂_t, a loop of its own that the PI's
 *   gains do not reach; a head moving in setpoint steps rang so: bench/loop steps20,
 *   interop/onvif-ipycam-loop), from level 2 the PI runs on cycle_gain^(level − 1)
 *   of its scheduled gains (s × that factor; default 1), phase 2 falls back
 *   (CS_SERVO_FALLBACK_CYCLE) and is held off for init_frames frames.
 *   After cycle_recover seconds without an event a level is given back. The swing
 *   window is in seconds, so the guard means the same at 5 and at 60 fps.
 * Limits, always: |rate| ≤ max_rate, and the next commanded angle pose + u stays in
 *   [min_angle, max_angle] (rate limited accordingly); the setpoint is clamped too.
 * Never NaN: a non-finite y, pose or dt is refused (CS_ERR_NUMERIC) with a valid hold
 *   command in *out (rate 0, setpoint unchanged, held = true); the sample counts as a
 *   lost frame.
 */
#ifndef COLORSERVO_SERVO_H
#define COLORSERVO_SERVO_H

#include "colorservo/common.h"
#include "colorservo/control.h"
#include "colorservo/ident.h"
#include "colorservo/delay.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest max_phase2_delay (frames): the delay-aware phase 2 was measured up to a
 * latency of 8 frames (d̂ ≈ 8.5), see "Delay-aware phase 2" above. */
#define CS_SERVO_MAX_PHASE2_DELAY 10.0

typedef enum {
  CS_SERVO_PHASE_PI = 1,        /* initialisation: PI + identification (3.2–3.3) */
  CS_SERVO_PHASE_FEEDBACK = 2,  /* observer-based state feedback (3.4) */
} cs_servo_phase;

typedef struct {
  double period;        /* nominal frame period T, s, (0, 1] (default 1/30) */
  double kp;            /* PI proportional gain, (deg/s)/deg, ≥ 0 (default 5) */
  double ki;            /* PI integral gain, (deg/s)/(deg·s), ≥ 0 (default 6) */
  double wn;            /* desired closed-loop natural frequency, rad/s (default 7) */
  double zeta;          /* desired damping (default 0.9) */
  bool use_s_poles;     /* true: use s_re/s_im instead of wn/zeta */
  double s_re[2], s_im[2];   /* desired s-plane poles (real pair or conjugate pair) */
  cs_ident_config ident;     /* identification (defaults of ident.h, except bias = false
                                and pole_bound = 1.2: the output has no disturbance and
                                the head integrates) */
  int init_frames;      /* minimum frames in phase 1, 1..100000 (default 45) */
  int lost_frames;      /* lost frames before falling back to phase 1, ≥ 1 (15) */
  int coast_frames;     /* lost frames phase 2 keeps the feed-forward, ≥ 0 (5) */
  double min_angle, max_angle;  /* deg, min < max (default −170, 170) */
  double max_rate;      /* deg/s, > 0 (default 120) */
  double obs_q;         /* plant observer process noise variance per state, > 0 (1e-2) */
  double obs_r;         /* plant observer measurement noise variance, deg², > 0 (1e-3) */
  double target_q;      /* target acceleration noise density, deg²/s³, > 0 (200; it
                           was 2000, which let a pose error of a few frames' motion
                           swing ω̂_t by ±20 deg/s frame to frame and the feed-forward
                           with it: bench/loop rate+50 at 10 fps 4.07 → 0.58 %) */
  double target_r;      /* target angle measurement variance, deg², > 0 (0.01) */
  bool feedforward;     /* phase 2 target-rate feed-forward (default true) */
  double excitation;    /* deg/s: amplitude of a pseudo-random binary probing signal
                           added to the PI command in phase 1 so that closed-loop data
                           excite the plant (identifiability), 0..max_rate (default 0) */
  uint32_t seed;        /* seed of the probing sequence, ≠ 0 (default 1) */
  double min_excitation; /* deg/s, ≥ 0: persistent excitation required for phase 2:
                           over the last ~2 s (exponential window of 60 frames) at least
                           a quarter of the frames must have a rate command that far or
                           farther from its running mean (default 2; one spike is not
                           persistent). An axis whose target hardly moves (tilt on a
                           horizontal pass-by) identifies its model from noise alone;
                           with that model a single bad detection set the state feedback
                           oscillating (main job, t ≈ 13 s): such an axis stays on the
                           PI. 0 disables the check */
  bool require_pose;    /* phase 2 only with a measured pose (default true): from the
                           integrated command alone the head's lag cannot be identified
                           and the target-rate estimate θ̂_t = pose + y then feeds back
                           through u_ff; measured on the pass-by of tests/control/servo.c
                           without feedback: 4.9× the PI's RMS error */
  double min_ramp_gain; /* plausible range of the model's ramp gain (see "Switch and */
  double max_ramp_gain; /* fall-back"), 0 < min < max (defaults 0.5, 3) */
  int diverge_frames;   /* consecutive runaway frames that end phase 2, 1..1000 (3) */
  double diverge_min;   /* deg, ≥ 0: |y| below this is never a runaway (default 1) */
  cs_delay_config delay; /* loop-delay estimator (delay.h defaults) */
  double delay_min_conf; /* confidence (delay.h) from which an estimate is taken, [0, 1]
                           (default 0.05); until then nominal_delay */
  double nominal_delay; /* frames, 0..delay.max_delay: the delay assumed before a
                           confident estimate (default 1: the default head's 40 ms) */
  double nominal_delay_time; /* s, [0, 1]: when > 0, nominal_delay is at most this long
                           (in frames of `period`; default 0.1: 1 frame up to 10 fps,
                           half a frame at 5 fps, where a whole frame was 4× the head's
                           latency and scheduled the PI to 0.37 of its gains for the
                           6 s the estimate took) */
  bool delay_comp;      /* phase 1 Smith-predictor compensation (default true) */
  double pi_phase_margin; /* deg, [0, 89]: PI gain schedule target, 0 = fixed gains
                           (default 45) */
  double max_phase2_delay; /* frames, 0..CS_SERVO_MAX_PHASE2_DELAY: the least phase-2
                           gate in frames whatever phase2_delay_time says (default 0:
                           the gate is phase2_delay_time; see "The gate") */
  double phase2_delay_time; /* s, [0, 1]: phase 2 only with the delay in use ≤ the gate,
                           fall-back above the gate + 1 frame; the gate is
                           max(max_phase2_delay, phase2_delay_time / period) frames, at
                           most CS_SERVO_MAX_PHASE2_DELAY (default 4/30 s: 4 frames at
                           30 fps, 8 at 60, 1.33 at 10; see "The gate") */
  bool phase2_delay_model; /* phase 2's model and observer carry the dead time d_m (see
                           "Delay-aware phase 2"; default true); false = the paper's
                           one-frame model whatever the delay (d_m = 1) */
  bool pi_feedforward;  /* phase 1: rate = ω̂_t + PI(e) (default true; see "Ramp and
                           acceleration following"); false = the plain PI */
  double pi_ff_tau;     /* s, [0, 10]: low-pass time constant of that ω̂_t (default 0
                           = none: 0.2 s measured no better in the main job — 8 seeds
                           side by side with the old servo, mean RMS 6.4 vs 8.7 px with
                           it, 4.9 vs 7.7 px without — and worse on the plant by its
                           lag: pass-by PI RMS 0.51 vs 0.35 deg at latency 1, with pose
                           noise mean 0.81 vs 0.78 deg) */
  bool cycle_guard;     /* the limit-cycle guard (default true; see "Limit-cycle guard") */
  double cycle_amp;     /* (0, 1]: a swing counts from cycle_amp·max_rate (0.25) */
  int cycle_crossings;  /* 2..16: sign changes of the swing that make a cycle (5) */
  double cycle_window;  /* s, (0, 10]: within this long (1) */
  double cycle_recover; /* s, ≥ 0: one guard level is given back after this long
                           without a cycle (20; 0 = never) */
  double cycle_gain;    /* (0, 1]: PI gain factor per guard level beyond 1 (default 1:
                           bench/loop measured lower gains worse on a fast target) */
  double phase2_min_fresh; /* [0, 1]: with require_pose, phase 2 is entered only while
                           at least this share of the frames of the last second had a
                           fresh measured pose (pose_valid, not pose_stale), and falls
                           back (POSE) below 0.6 × this (default 0.67: a report about
                           every frame; an extrapolated pose identifies the
                           extrapolation, not the head) */
  double p2_ki;         /* (deg/s)/(deg·s), [0, 100]: phase 2 integral gain at 30 fps,
                           scaled with the period (see "Phase 2 integral"; default 2,
                           0 = the paper's eq. 37 alone) */
  bool gain_learn;      /* learn the head's speed table for the feed-forward (see
                           "Speed-table gain"; default true) */
  double pose_rate_sigma; /* deg/s, ≥ 0: the growth of a pose estimate's error with
                           the age of its report (see "Target estimator and pose
                           age"; default 10; 0 = stale poses never correct it) */
  bool position_commands; /* the head is sent setpoints (out->setpoint, command=abs),
                           not rates: a position servo has no speed table, so no gain
                           map is learned or used whatever gain_learn says (its lag
                           read as a low gain: bench/loop abs-so-z1 at 60 fps learned
                           0.5–0.7 for a linear head; default false) */
} cs_servo_config;

/* Why phase 2 last ended (cs_servo_axis_get_fallbacks). */
typedef enum {
  CS_SERVO_FALLBACK_NONE = 0,
  CS_SERVO_FALLBACK_LOST,         /* target lost for more than lost_frames */
  CS_SERVO_FALLBACK_POSE,         /* pose no longer measured (require_pose) */
  CS_SERVO_FALLBACK_MODEL,        /* identification not CONVERGED / model not sane */
  CS_SERVO_FALLBACK_IMPLAUSIBLE,  /* ramp gain outside [min_ramp_gain, max_ramp_gain] */
  CS_SERVO_FALLBACK_RUNAWAY,      /* error growing under a clamped or wrong-way command */
  CS_SERVO_FALLBACK_DELAY,        /* loop delay beyond the phase-2 gate + 1 frame */
  CS_SERVO_FALLBACK_CYCLE,        /* the limit-cycle guard fired */
} cs_servo_fallback;

typedef struct {
  double y;             /* deg, target angle off the optical axis (α or β) */
  bool valid;           /* false: target lost in this frame (y ignored) */
  double pose;          /* deg, measured axis angle */
  bool pose_valid;      /* false: use the integrated command as the pose */
  double dt;            /* s since the previous step; ≤ 0 means cfg.period */
  bool pose_stale;      /* true: pose is valid but no new measurement came this frame
                           (an estimate moved on from an older report, pose.h): used for
                           control, not for the delay estimate, the target estimator
                           (θ_t = pose + y is only corrected on fresh poses) or the gain
                           map, and it counts against phase2_min_fresh (false = fresh;
                           zero-initialised inputs keep the old meaning) */
  double pose_age;      /* s, ≥ 0: how old the report is that the pose was moved on
                           from (pose.h cs_pose_estimate.age). With pose_age > 0 a
                           stale pose corrects the target estimator too, weighted by
                           its age (see "Target estimator and pose age"); 0 = not
                           known: stale poses do not correct it */
} cs_servo_input;

typedef struct {
  cs_servo_phase phase;
  double u;             /* deg commanded over the next period (= rate·T) */
  double rate;          /* deg/s, velocity command */
  double delivered;     /* deg/s, the rate the head is expected to move at under
                           `rate`: rate·g(rate) through the learned speed table (see
                           "Speed-table gain"; = rate without one, 0 when held). What
                           a pose estimate is told as the rate command (pose.h
                           cs_pose_command_rate): it extrapolates the head between
                           replies from it */
  double setpoint;      /* deg, absolute command (integrated, clamped) */
  double pose;          /* deg, pose used this step */
  double target_angle;  /* deg, estimated absolute target angle θ̂_t */
  double target_rate;   /* deg/s, estimated target rate ω̂_t */
  double u_ff;          /* deg, feed-forward part of u (phase 2) */
  bool held;            /* non-finite input: hold command */
  bool limited;         /* a rate or angle limit clamped the command */
  int lost_count;       /* consecutive lost frames */
} cs_servo_output;

typedef struct cs_servo_axis cs_servo_axis;

void cs_servo_config_default (cs_servo_config *cfg);
/* CS_OK, or CS_ERR_ARG for any value out of range (including the poles: they must
 * map into the primary strip with the period, see control.h) or a bad ident config. */
cs_status cs_servo_config_validate (const cs_servo_config *cfg);

cs_status cs_servo_axis_create (const cs_servo_config *cfg, cs_servo_axis **out);
void cs_servo_axis_destroy (cs_servo_axis *ax);
/* Back to phase 1 with zero model, observers and integrator; setpoint = `pose`. */
void cs_servo_axis_reset (cs_servo_axis *ax, double pose);
/* Replaces the configuration while running: gains, poles, limits and frame counts
 * apply at the next step; a changed ident config restarts the identification (and
 * so phase 1). CS_ERR_ARG keeps the old configuration. */
cs_status cs_servo_axis_set_config (cs_servo_axis *ax, const cs_servo_config *cfg);
void cs_servo_axis_get_config (const cs_servo_axis *ax, cs_servo_config *cfg);

/* One frame. Returns CS_OK, CS_ERR_ARG (NULL), or CS_ERR_NUMERIC (non-finite input;
 * *out still holds a safe hold command). */
cs_status cs_servo_axis_step (cs_servo_axis *ax, const cs_servo_input *in,
    cs_servo_output *out);

/* Introspection (telemetry, messages, tests). */
void cs_servo_axis_get_model (const cs_servo_axis *ax, cs_arx *out);
cs_ident_state cs_servo_axis_get_ident_state (const cs_servo_axis *ax);
double cs_servo_axis_get_npe (const cs_servo_axis *ax);
/* Current feedback gain K = [K1, K2] (zeros until a sane model exists). */
void cs_servo_axis_get_gain (const cs_servo_axis *ax, double K[2]);
/* Observer state x̂ (2 values). */
void cs_servo_axis_get_state (const cs_servo_axis *ax, double x[2]);

/* Number of phase 2 → 1 fall-backs since reset (0 for NULL); *last (may be NULL)
 * receives the reason of the latest one (CS_SERVO_FALLBACK_NONE if none). */
int cs_servo_axis_get_fallbacks (const cs_servo_axis *ax, cs_servo_fallback *last);
const char *cs_servo_fallback_name (cs_servo_fallback f);

/* Loop-delay state of an axis (telemetry, tests); see "Loop delay" above. */
typedef struct {
  double delay;         /* frames, the delay in use (accepted estimate or nominal) */
  double estimate;      /* frames, the estimator's latest d̂ (delay.h) */
  double confidence;    /* its confidence, [0, 1] */
  double pi_scale;      /* s ∈ (0, 1]: the PI runs on s·kp, s²·ki */
  double ramp_gain;     /* −cs_arx_ramp_gain of the current model (plausibility check) */
  int model_delay;      /* d_m, frames: the identified model's dead time (≥ 1) */
  int guard_level;      /* limit-cycle guard: gains × 0.5^level (0 = off) */
  int guard_events;     /* limit cycles detected since reset */
} cs_servo_loop_info;

/* Fills *out (zeros for NULL ax; nothing for NULL out). */
void cs_servo_axis_get_loop (const cs_servo_axis *ax, cs_servo_loop_info *out);

const char *cs_servo_phase_name (cs_servo_phase p);

#ifdef __cplusplus
}
#endif
#endif
