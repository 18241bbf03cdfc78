# The thesis's published figures beside the key of our computed counterpart.
#
# One entry per figure: id (unique), reference (where the thesis states it), quantity, unit,
# thesis (a number, a range [low, high], or a bound "> x" / "< x" for a claim stated in words),
# ours (the key of the computed counterpart, see qcontrol/report/results.py: a path
# [scenario, <scenario>, <case>, <method>, <metric>] or [vision, <experiment>, <row>, <column>],
# or an operation {subtract|divide|improvement: [key, key]} / {scale: k, of: key}), why (one line:
# why the two differ), and optionally headline: true (also in the headline table) and
# full_only: true (the case is left out of `qcontrol demo --quick`).
#
# `qcontrol demo` fails with a clear error when a key does not resolve in what it computed;
# tests/test_report.py checks every scenario and experiment named here exists.
# Page context: the thesis text in shared/seeds (chapters III-VI); section numbers are the thesis's.
version: 1
sections:
  - id: saccade
    title: Saccade-like motion vs step (Figs 6-7, Table 1)
    text: >
      §3.1: the vibration-suppression (phase-vector / MSDSVS) command settles "within 55 ms"
      (Fig 6); a 30 fps camera sees its first frame free of motion blur at the 4th frame
      after the command, the step's at the 6th (Fig 7). Ours: the exact closed-form response
      of the identified 2nd-order model (14.4 Hz, zeta 0.19), 2 % band, frame k exposed 10 ms
      from (k-1)/30 s, "still" = at most 0.05 deg of motion in the exposure
      (scenarios/saccade_fig6_7.yaml).
    figures:
      - id: fig6_settling
        reference: Fig 6(a), §3.1
        quantity: settling time of the vibration-suppression command, 0 -> 4 levels
        unit: ms
        thesis: "<= 55"
        ours: [scenario, saccade_fig6_7, "0->4", MSDSVS bounded, settling_time_ms]
        why: noise-free model with an exact zero-residual command vs an encoder on hardware (friction, flexibility, unstated band)
        headline: true
      - id: table1_settling_4
        reference: Table 1
        quantity: settling time of point-to-point movements (0 -> 4)
        unit: ms
        thesis: [55, 65]
        ours: [scenario, saccade_fig6_7, "0->4", MSDSVS bounded, settling_time_ms]
        why: the thesis's range is measured over its moves; ours is the model's 2 % settling of one move
      - id: table1_settling_8
        reference: Table 1
        quantity: settling time of point-to-point movements (0 -> 8)
        unit: ms
        thesis: [55, 65]
        ours: [scenario, saccade_fig6_7, "0->8", MSDSVS bounded, settling_time_ms]
        why: as above; a larger move settles sooner here because the command's switches spread over less of a period
      - id: table1_velocity_8
        reference: Table 1
        quantity: peak velocity of a saccade (0 -> 8, MSDSVS)
        unit: deg/s
        thesis: [200, 350]
        ours: [scenario, saccade_fig6_7, "0->8", MSDSVS bounded, peak_velocity_deg_s]
        why: the model's peak velocity; the thesis's move sizes for the range are not stated
      - id: fig7_first_still_vs
        reference: Fig 7(a), §3.1.1
        quantity: first frame free of motion blur, vibration suppression (0 -> 4)
        unit: frame
        thesis: 4
        ours: [scenario, saccade_fig6_7, "0->4", MSDSVS bounded, first_still_frame]
        why: frame timing relative to the command and the blur threshold are ours (10 ms exposure, 0.05 deg); the thesis judged by eye
        headline: true
      - id: fig7_first_still_step
        reference: Fig 7(b), §3.1.1
        quantity: first frame free of motion blur, step (0 -> 4)
        unit: frame
        thesis: 6
        ours: [scenario, saccade_fig6_7, "0->4", step, first_still_frame]
        why: the model's step rings (zeta 0.19) above 0.05 deg per exposure until frame 7; the hardware's extra friction damps it sooner
        headline: true

  - id: model
    title: The identified model and its amplitude rule (Fig 9, Fig 11, §3.2)
    text: >
      §3.2.1-3.2.2: a step response (Fig 9) identified 14.4 Hz and zeta 0.19; full-stroke
      steps ring at 16.1 Hz (Fig 11(a)), "approximately a variation of 12 %". Our plant
      takes these identified values (qc.Plant.thesis()) and applies the amplitude rule per
      move (16.1 Hz for moves of at least 77 % of full stroke); fitting them from a measured
      response is qc.identify's job.
    figures:
      - id: fig9_frequency
        reference: Fig 9, §3.2.1
        quantity: natural frequency of the step-response model (0 -> 4)
        unit: Hz
        thesis: 14.4
        ours: [scenario, step_fig9, "0->4", step, evaluation_plant, natural_frequency_hz]
        why: the model uses the thesis's identified value (ratio 1 by construction, not a re-identification)
      - id: fig9_damping
        reference: Fig 9, §3.2.1
        quantity: damping ratio of the step-response model
        unit: "-"
        thesis: 0.19
        ours: [scenario, step_fig9, "0->4", step, evaluation_plant, damping_ratio]
        why: the model uses the thesis's identified value (ratio 1 by construction)
      - id: fig11_full_stroke
        reference: Fig 11(a), §3.2.2
        quantity: natural frequency used for a full-stroke move (0 -> 16)
        unit: Hz
        thesis: 16.1
        ours: [scenario, saccade_sweep, "0->16", step, evaluation_plant, natural_frequency_hz]
        why: the amplitude rule picks the thesis's full-stroke value for moves >= 77 % of the stroke
      - id: fig11_variation
        reference: Fig 11(a), §3.2.2
        quantity: full-stroke / small-move natural frequency
        unit: "-"
        thesis: 1.12
        ours: {divide: [[scenario, saccade_sweep, "0->16", step, evaluation_plant, natural_frequency_hz],
                        [scenario, saccade_sweep, "0->4", step, evaluation_plant, natural_frequency_hz]]}
        why: the thesis rounds 16.1 / 14.4 = 1.118 to "12 %"
      - id: fig11_settling_step
        reference: §3.1, Fig 6
        quantity: step settling time (2 % band) of the model, 0 -> 4
        unit: ms
        thesis: "> 55"
        ours: [scenario, step_fig9, "0->4", step, settling_time_ms]
        why: "the thesis: a step 'shows considerable oscillation resulting in a longer settling time' than the shaped command's 55 ms; ours is the analytic 2 % settling of the 2nd-order model"

  - id: sensitivity
    title: Sensitivity to the model's parameters (Fig 12, §3.3)
    text: >
      §3.3: with calibrated 14.4 Hz and zeta 0.19 the predicted motion has no error; the
      estimate "is not robust to the frequency parameter error" in particular, and robust
      commands cost "more switching ... and a longer settling time". Ours: the mismatch
      experiment's RMS error of the predicted PSF path (pixels, VGA, 60 deg field) for a
      step frame; the robust (ZVD-like) MSDSVS variant of scenarios/saccade_robust.yaml.
    figures:
      - id: fig12_calibrated
        reference: Fig 12, §3.3
        quantity: error of the predicted motion with calibrated parameters
        unit: px
        thesis: 0
        ours: [vision, mismatch, {frame: "step 0->4, frame 2", parameter: exact}, RMS path error px]
        why: both exactly zero (the thesis plots RMS position error in deg, ours the PSF path in px)
      - id: fig12_frequency_vs_damping
        reference: Fig 12(a) vs 12(b), §3.3
        quantity: path error per % of frequency error / per % of damping error
        unit: "-"
        thesis: "> 1"
        ours: {divide: [{scale: 0.2, of: [vision, mismatch, {frame: "step 0->4, frame 2", parameter: natural frequency, "error %": 5}, RMS path error px]},
                        {scale: 0.05, of: [vision, mismatch, {frame: "step 0->4, frame 2", parameter: damping ratio, "error %": 20}, RMS path error px]}]}
        why: "the thesis's claim in words; ours: +5 % frequency and +20 % damping errors, path error scaled per % of error"
      - id: s33_robust_switches
        reference: §3.3
        quantity: unit switches of the robust command / of MSDSVS (0 -> 4)
        unit: "-"
        thesis: "> 1"
        ours: {divide: [[scenario, saccade_robust, "0->4", MSDSVS robust (ZVD-like), n_switches],
                        [scenario, saccade_robust, "0->4", MSDSVS, n_switches]]}
        why: the thesis states it in words; ours from the exact designs
      - id: s33_robust_settling
        reference: §3.3
        quantity: settling of the robust command / of MSDSVS (0 -> 4)
        unit: "-"
        thesis: "> 1"
        ours: {divide: [[scenario, saccade_robust, "0->4", MSDSVS robust (ZVD-like), settling_time_ms],
                        [scenario, saccade_robust, "0->4", MSDSVS, settling_time_ms]]}
        why: the thesis states it in words; ours from the exact designs (2 % band)

  - id: deblurring
    title: Dynamics-based deblurring of the frame of interest (Figs 15-25)
    text: >
      §3.6: the blurry frames of the step (test set #2, Figs 17-18) and of oscillations
      (test sets #3-#5, Figs 19-24) are restored by Richardson-Lucy with the dynamics PSF;
      Fig 25 scores them by the difference value (eqs 14-15, normalised by the proposed
      method's). The thesis compares against blind methods we do not have; ours compares
      the blurry frame with the restored one (VGA renders of the scikit-image astronaut with
      shot and read noise, the true plant = the PSF's plant).
    figures:
      - id: fig25_step
        reference: "Fig 25, test set #2 (Figs 17-18)"
        quantity: difference value of the blurry step frame / of the deblurred (Richardson-Lucy)
        unit: "-"
        thesis: "> 1"
        ours: [vision, saccade_vs_step, {command: "step 0->4", frame: 2}, diff blurry]
        why: "the thesis: 'the proposed method shows the most distinguishable letters'; ours: rendered frame, known ground truth"
      - id: fig25_saccade
        reference: "Fig 25, test set #1 (Figs 15-16)"
        quantity: difference value of the blurry MSDSVS frame / of the deblurred
        unit: "-"
        thesis: "> 1"
        ours: [vision, saccade_vs_step, {command: "MSDSVS 0->4", frame: 2}, diff blurry]
        why: "the frame is barely blurred (2 px path): Richardson-Lucy's noise gain costs more than it restores (the sparse method does beat the blurry frame, see vision: saccade_vs_step); the thesis's camera had less noise"
      - id: fig25_oscillation
        reference: "Fig 25, test set #3 (Figs 19-20, 1 PZT step)"
        quantity: difference value of the blurry oscillation frame / of the deblurred
        unit: "-"
        thesis: "> 1"
        ours: [vision, oscillation, 1, diff blurry]
        why: a rendered 10.4 fps frame of a 1-level square wave (our shot + read noise model); the thesis's frame shows dark noise (§3.6)
      - id: fig15_psnr_gain
        reference: "Figs 17-18 (test set #2)"
        quantity: PSNR gain of Richardson-Lucy over the blurry step frame
        unit: dB
        thesis: "> 0"
        ours: {subtract: [[vision, saccade_vs_step, {command: "step 0->4", frame: 2}, PSNR richardson_lucy dB], [vision, saccade_vs_step, {command: "step 0->4", frame: 2}, PSNR blurry dB]]}
        why: the thesis had no ground truth at pixel level (a clean frame at rest); ours is rendered

  - id: ocr
    title: Evaluation by OCR (§3.9, Figs 37-44)
    text: >
      §3.9: printed text at VGA, 30 fps, mean rate 32.5 deg/s in the exposure, recognised by
      MS OneNote 2010; the blurry sentence is read at 5 % (Fig 44) and the dynamics-based
      restoration reads best, 57.8 points above the conventional methods (§3.10). Ours:
      Tesseract on the rendered page (step 0 -> 2, sentence, medium print), the peer is
      scikit-image's unsupervised Wiener given the same dynamics PSF.
    figures:
      - id: fig44_blurry
        reference: Fig 44, §3.9
        quantity: recognition rate of the blurry sentence
        unit: "%"
        thesis: 5
        ours: [vision, ocr, {command: "step 0->2", text: sentence, print: "medium*"}, blurry %]
        why: Tesseract 5 on a synthetic page (16 px capitals) reads blur better than OneNote 2010 on a photographed one
        headline: true
      - id: fig44_deblurred
        reference: Fig 44, §3.9
        quantity: recognition rate of the deblurred sentence (Richardson-Lucy)
        unit: "%"
        thesis: "> 5"
        ours: [vision, ocr, {command: "step 0->2", text: sentence, print: "medium*"}, richardson_lucy %]
        why: the thesis plots the rate without stating it; the exact PSF of a noise-free model restores almost every character
      - id: s310_vs_peers
        reference: §3.10
        quantity: recognition rate, dynamics-based minus the peer method
        unit: points
        thesis: 57.8
        ours: {subtract: [[vision, ocr, {command: "step 0->2", text: sentence, print: "medium*"}, richardson_lucy %],
                          [vision, ocr, {command: "step 0->2", text: sentence, print: "medium*"}, unsupervised_wiener %]]}
        why: the thesis's peers were blind (they estimated the PSF from the image); ours gets the same dynamics PSF, so it reads as well

  - id: times
    title: Computation times (Tables 2-3, 7-10, §4.2.2)
    text: >
      Table 2: PSF + Richardson-Lucy in MATLAB on the thesis's desktop CPU (test sets #1, #3,
      #5: VGA with 21x21, 11x11, 35x35 kernels, Table 3); Tables 7-8: the same on its GPU
      (sets of Table 6; the text names neither the CPU nor the GPU model); §4.2.2: the PSF on
      the FPGA in 30 us; Tables 9-10: stitching per VGA image. Ours:
      the timing experiment on this shared 2-core CPU (NumPy/SciPy FFTs), median of 3 runs.
    figures:
      - id: s422_psf
        reference: §4.2.2
        quantity: PSF of one frame from the command
        unit: ms
        thesis: 0.03
        ours: [vision, timing, {case: psf}, median ms]
        why: FPGA at 100 kHz in parallel with the exposure vs a closed-form path sampled in NumPy after it
      - id: table2_set1
        reference: "Table 2, set #1 (VGA, 21x21)"
        quantity: PSF + Richardson-Lucy, colour
        unit: ms
        thesis: 1840
        ours: [vision, timing, {case: deblur, image: 640x480, kernel: 21, channels: 3, method: richardson_lucy}, median ms]
        why: MATLAB on the thesis's desktop (model not stated) vs planned NumPy FFTs with mirror padding here
        headline: true
      - id: table2_set3
        reference: "Table 2, set #3 (VGA, 11x11)"
        quantity: PSF + Richardson-Lucy, colour
        unit: ms
        thesis: 1120
        ours: [vision, timing, {case: deblur, image: 640x480, kernel: 11, channels: 3, method: richardson_lucy}, median ms]
        why: "as set #1"
        full_only: true
      - id: table2_set5
        reference: "Table 2, set #5 (VGA, 35x35)"
        quantity: PSF + Richardson-Lucy, colour
        unit: ms
        thesis: 1880
        ours: [vision, timing, {case: deblur, image: 640x480, kernel: 35, channels: 3, method: richardson_lucy}, median ms]
        why: "as set #1"
        full_only: true
      - id: table7_set3_rl
        reference: "Table 7, set #3 (VGA, 41x41)"
        quantity: Richardson-Lucy, colour
        unit: ms
        thesis: 26.7
        ours: [vision, timing, {case: deblur, image: 640x480, kernel: 41, channels: 3, method: richardson_lucy}, median ms]
        why: the thesis's GPU (model not stated) vs this CPU
        headline: true
      - id: table7_set3_wiener
        reference: "Table 7, set #3 (VGA, 41x41)"
        quantity: Wiener, colour
        unit: ms
        thesis: 16.2
        ours: [vision, timing, {case: deblur, image: 640x480, kernel: 41, channels: 3, method: wiener}, median ms]
        why: a GPU vs this CPU; one FFT pass either way
      - id: table7_set4_rl
        reference: "Table 7, set #4 (VGA, 31x31)"
        quantity: Richardson-Lucy, colour
        unit: ms
        thesis: 25.9
        ours: [vision, timing, {case: deblur, image: 640x480, kernel: 31, channels: 3, method: richardson_lucy}, median ms]
        why: a GPU vs this CPU
        full_only: true
      - id: table7_set1_rl
        reference: "Table 7, set #1 (UVGA, 35x35)"
        quantity: Richardson-Lucy, colour
        unit: ms
        thesis: 52.1
        ours: [vision, timing, {case: deblur, image: 1280x960, kernel: 35, channels: 3, method: richardson_lucy}, median ms]
        why: a GPU vs this CPU
        full_only: true
      - id: table7_set2_wiener
        reference: "Table 7, set #2 (UVGA, 75x75)"
        quantity: Wiener, colour
        unit: ms
        thesis: 47.7
        ours: [vision, timing, {case: deblur, image: 1280x960, kernel: 75, channels: 3, method: wiener}, median ms]
        why: a GPU vs this CPU
        full_only: true
      - id: table8_set3_rl
        reference: "Table 8, set #3 (VGA, 41x41)"
        quantity: Richardson-Lucy, grey
        unit: ms
        thesis: 9.8
        ours: [vision, timing, {case: deblur, image: 640x480, kernel: 41, channels: 1, method: richardson_lucy}, median ms]
        why: a GPU vs this CPU
      - id: table8_set3_wiener
        reference: "Table 8, set #3 (VGA, 41x41)"
        quantity: Wiener, grey
        unit: ms
        thesis: 9.9
        ours: [vision, timing, {case: deblur, image: 640x480, kernel: 41, channels: 1, method: wiener}, median ms]
        why: a GPU vs this CPU
      - id: table8_set2_rl
        reference: "Table 8, set #2 (UVGA, 75x75)"
        quantity: Richardson-Lucy, grey
        unit: ms
        thesis: 30.9
        ours: [vision, timing, {case: deblur, image: 1280x960, kernel: 75, channels: 1, method: richardson_lucy}, median ms]
        why: a GPU vs this CPU
        full_only: true
      - id: table10_vga
        reference: Table 10 (CPU), VGA
        quantity: dynamics-based stitching per image
        unit: ms
        thesis: 28.9
        ours: [vision, timing, {case: stitch}, median ms]
        why: both on a CPU (the thesis's desktop vs this shared 2-core machine); ours feather-blends on a cylinder
        headline: true
      - id: table9_vga
        reference: Table 9 (GPU), VGA
        quantity: dynamics-based stitching per image
        unit: ms
        thesis: 11.1
        ours: [vision, timing, {case: stitch}, median ms]
        why: a GPU vs this CPU

  - id: scan
    title: Scan time vs image quality (Fig 53, §5.1)
    text: >
      §5.1: four equally spaced positions over 16 levels, one frame at each; with the step
      "the same quality of estimated latent images cannot be achieved in the same time".
      Ours: the panorama_scan experiment (difference value of the deblurred frames against
      sharp ones, lower is better) at t_stationary = 113 ms, and the scan_fig53 scenario.
    figures:
      - id: fig53_step_vs_vs
        reference: Fig 53, §5.1
        quantity: difference value, step / MSDSVS, same scan time (t_stationary 113 ms)
        unit: "-"
        thesis: "> 1"
        ours: {divide: [[vision, panorama_scan, {method: step, "t_stationary ms": 113}, difference mean],
                        [vision, panorama_scan, {method: "MSDSVS (vibration suppression)", "t_stationary ms": 113}, difference mean]]}
        why: rendered frames, 4 trials in the thesis vs seeded noise here
        headline: true
      - id: fig54_blur_step_vs_vs
        reference: Figs 52-54, §5.1
        quantity: largest motion in an exposure, step minus MSDSVS (60 ms moves)
        unit: deg
        thesis: "> 0"
        ours: {subtract: [[scenario, scan_fig53, "scan 0-4-8-12-16", step, max_exposure_motion_deg],
                          [scenario, scan_fig53, "scan 0-4-8-12-16", MSDSVS min_switches, max_exposure_motion_deg]]}
        why: exact model motion in each 33 ms exposure; the thesis judged the frames

  - id: panorama
    title: Dynamics-based panorama (Figs 58-60, §5.4)
    text: >
      §5.4: 17 VGA frames swept at 36.1 deg/s mean rate, stitched from the model; the
      dynamics-based panorama scores 41 % better than MS ICE, PTGui and Panoweaver on
      average (Fig 60, difference value against the clean panorama). Ours: the
      panorama_sweep experiment against OpenCV's feature-based cv2.Stitcher on the same
      blurry frames (17 frames; 5 with --quick).
    figures:
      - id: fig60_vs_feature
        reference: Fig 60, §5.4.1
        quantity: difference value, dynamics + deblurring vs the feature-based stitcher (lower by)
        unit: fraction
        thesis: 0.41
        ours: {improvement: [[vision, panorama_sweep, "dynamics + Wiener deblurring", difference],
                             [vision, panorama_sweep, {case: "cv2.Stitcher PANORAMA (feature-based)*"}, difference]]}
        why: one open-source peer (cv2.Stitcher) on rendered frames vs three commercial programs given two extra clean frames
        headline: true
        full_only: true   # --quick renders 5 QVGA frames, on which cv2.Stitcher drops one frame (no value)
      - id: fig58_deblur_gain
        reference: Fig 58(a) vs 58(b)
        quantity: difference value, blurry frames / deblurred frames (dynamics placement)
        unit: "-"
        thesis: "> 1"
        ours: {divide: [[vision, panorama_sweep, "dynamics, blurry at the PSF centroid (eqs 30-32)", difference],
                        [vision, panorama_sweep, "dynamics + Wiener deblurring", difference]]}
        why: the thesis shows it ("the output image is enhanced"); ours against the sharp panorama (VGA; at --quick's QVGA the blur halves and blurry and deblurred score alike)
        full_only: true

  - id: side
    title: Side analyses (§5.5, Fig 61, Appendix C)
    text: >
      §5.5: the mount's transmissibility (eq 35, Fig 61) decays high-frequency disturbances;
      Appendix C: deblurred frames give more (and more accurate) SIFT + RANSAC feature matches
      than blurry ones (Figs 101-102). Ours: qcontrol.transmissibility on the 2nd-order thesis
      plant, and the feature_matches experiment on the §5.4 sweep's frames.
    figures:
      - id: fig61_high_frequency
        reference: Fig 61, eq 35
        quantity: camera / base motion at 100 Hz
        unit: "-"
        thesis: "< 1"
        ours: [results, transmissibility, gain, "100 Hz"]
        why: the same base-excited 2nd-order model; the thesis plots it without stating values
      - id: appc_inliers
        reference: Appendix C, Figs 101-102
        quantity: RANSAC inliers between neighbouring frames, deblurred / blurry
        unit: "-"
        thesis: "> 1"
        ours: {divide: [[vision, feature_matches, "deblurred (Wiener)", inliers mean], [vision, feature_matches, blurry, inliers mean]]}
        why: "rendered frames with the exact PSF; the thesis shows two photographed pairs"
        headline: true

  - id: pursuit
    title: Smooth pursuit, PWM-LQR vs pulse primitives (Figs 73, 77, Table 13)
    text: >
      §6.2-6.3: PWM-quantized LQR at 1 kHz tracks a slow ramp with high-frequency unit
      switching (Fig 73); the pulse primitives of Algorithm 1 need far fewer switches
      (Fig 77). Table 13 gives the RMS position errors on hardware (laser sensor) for four
      profiles within one level. Ours: designed on the 2nd-order part of the 3rd-order model
      (11.4 Hz, zeta 0.19, tau 5 ms) with the eq 42 lag compensation, evaluated exactly on
      the 3rd-order plant; PWM is open loop with the same pulses.
    figures:
      - id: fig73_switches
        reference: Fig 73 vs Fig 77
        quantity: unit switches, PWM-LQR / pulse primitives (slow ramp)
        unit: "-"
        thesis: "> 1"
        ours: {divide: [[scenario, fig73_slow_ramp, ramp 229 ms, PWM-LQR 1 kHz, n_switches],
                        [scenario, fig73_slow_ramp, ramp 229 ms, proposed (Algorithm 1 + tail), n_switches]]}
        why: the thesis shows it (Fig 73(b)); ours counts the exact designs
        headline: true
      - id: fig73_unit_rate
        reference: Fig 73(b)
        quantity: fastest unit switching rate, PWM-LQR / pulse primitives
        unit: "-"
        thesis: "> 1"
        ours: {divide: [[scenario, fig73_slow_ramp, ramp 229 ms, PWM-LQR 1 kHz, max_unit_rate_hz],
                        [scenario, fig73_slow_ramp, ramp 229 ms, proposed (Algorithm 1 + tail), max_unit_rate_hz]]}
        why: fixed unit allocation; the thesis calls it "high-frequency switching in the individual PZTs"
      - id: table13_test1_proposed
        reference: Table 13, test 1
        quantity: RMS position error, proposed (ramp, 500 ms, 18 pulses)
        unit: deg
        thesis: 0.0259
        ours: [scenario, table13_test1, ramp 500 ms, Algorithm 1, rms_error_deg]
        why: "noise-free 3rd-order model vs laser-sensor measurement; here worse than the thesis and than open-loop PWM: the midpoint primitive is one late step onto the next level and lags the ramp (docs/pursuit.md)"
      - id: table13_test1_pwm
        reference: Table 13, test 1
        quantity: RMS position error, PWM
        unit: deg
        thesis: 0.0309
        ours: [scenario, table13_test1, ramp 500 ms, open-loop PWM, rms_error_deg]
        why: open-loop PWM with the same pulses, simulated
      - id: table13_test2_proposed
        reference: Table 13, test 2
        quantity: RMS position error, proposed (half triangle, 360 ms, 20 pulses)
        unit: deg
        thesis: 0.0319
        ours: [scenario, table13_test2, half_triangle 360 ms, Algorithm 1, rms_error_deg]
        why: noise-free 3rd-order model vs hardware
        headline: true
      - id: table13_test2_pwm
        reference: Table 13, test 2
        quantity: RMS position error, PWM
        unit: deg
        thesis: 0.0644
        ours: [scenario, table13_test2, half_triangle 360 ms, open-loop PWM, rms_error_deg]
        why: open-loop PWM with the same pulses, simulated
      - id: table13_test3_proposed
        reference: Table 13, test 3
        quantity: RMS position error, proposed (half sine, 407 ms, 20 pulses)
        unit: deg
        thesis: 0.0210
        ours: [scenario, table13_test3, half_sine 407 ms, Algorithm 1, rms_error_deg]
        why: noise-free 3rd-order model vs hardware
      - id: table13_test3_pwm
        reference: Table 13, test 3
        quantity: RMS position error, PWM
        unit: deg
        thesis: 0.0744
        ours: [scenario, table13_test3, half_sine 407 ms, open-loop PWM, rms_error_deg]
        why: open-loop PWM with the same pulses, simulated
      - id: table13_test4_proposed
        reference: Table 13, test 4
        quantity: RMS position error, proposed (|sine|, 350 ms, 20 pulses)
        unit: deg
        thesis: 0.0368
        ours: [scenario, table13_test4, abs_sine 350 ms, Algorithm 1, rms_error_deg]
        why: noise-free 3rd-order model vs hardware
      - id: table13_test4_pwm
        reference: Table 13, test 4
        quantity: RMS position error, PWM
        unit: deg
        thesis: 0.1862
        ours: [scenario, table13_test4, abs_sine 350 ms, open-loop PWM, rms_error_deg]
        why: open-loop PWM with the same pulses, simulated

  - id: tail
    title: Tracking then vibration suppression (Tables 14-15, Fig 85)
    text: >
      §6.3.5: tracking during the acquisition window, then two switches that cancel the
      residual vibration (eqs 62-71), against tracking only. Table 15 (hardware): the
      improvement in settling time and the reduction in switches. The thesis does not
      state the three velocity profiles (scenarios/table14_tests5_10.yaml chooses them);
      settling into 2 % of the level from t = 0 on the 3rd-order model.
    figures:
      - {id: table15_test5_settling, reference: "Table 15, test 5", quantity: improvement in settling time, unit: ms, thesis: 209,
         ours: {subtract: [[scenario, table14_tests5_10, test 5, tracking only, settling_time_ms], [scenario, table14_tests5_10, test 5, tracking + tail, settling_time_ms]]},
         why: "our profile is chosen (a ramp; the thesis does not state its profiles) and the model has no friction: the gain depends on the residual our tracking leaves"}
      - {id: table15_test5_switches, reference: "Table 15, test 5", quantity: reduction in switches, unit: switches, thesis: 23,
         ours: {subtract: [[scenario, table14_tests5_10, test 5, tracking only, n_switches], [scenario, table14_tests5_10, test 5, tracking + tail, n_switches]]},
         why: the switch count depends on the (unstated) profile and the pulse count}
      - {id: table15_test6_settling, reference: "Table 15, test 6", quantity: improvement in settling time, unit: ms, thesis: 43,
         ours: {subtract: [[scenario, table14_tests5_10, test 6, tracking only, settling_time_ms], [scenario, table14_tests5_10, test 6, tracking + tail, settling_time_ms]]},
         why: as test 5}
      - {id: table15_test6_switches, reference: "Table 15, test 6", quantity: reduction in switches, unit: switches, thesis: 8,
         ours: {subtract: [[scenario, table14_tests5_10, test 6, tracking only, n_switches], [scenario, table14_tests5_10, test 6, tracking + tail, n_switches]]},
         why: as test 5}
      - {id: table15_test7_settling, reference: "Table 15, test 7", quantity: improvement in settling time, unit: ms, thesis: 393,
         ours: {subtract: [[scenario, table14_tests5_10, test 7, tracking only, settling_time_ms], [scenario, table14_tests5_10, test 7, tracking + tail, settling_time_ms]]},
         why: an S-curve profile chosen here (the thesis's is not stated)}
      - {id: table15_test7_switches, reference: "Table 15, test 7", quantity: reduction in switches, unit: switches, thesis: 16,
         ours: {subtract: [[scenario, table14_tests5_10, test 7, tracking only, n_switches], [scenario, table14_tests5_10, test 7, tracking + tail, n_switches]]},
         why: as test 7}
      - {id: table15_test8_settling, reference: "Table 15, test 8", quantity: improvement in settling time, unit: ms, thesis: 97,
         ours: {subtract: [[scenario, table14_tests5_10, test 8, tracking only, settling_time_ms], [scenario, table14_tests5_10, test 8, tracking + tail, settling_time_ms]]},
         why: as test 7}
      - {id: table15_test8_switches, reference: "Table 15, test 8", quantity: reduction in switches, unit: switches, thesis: 8,
         ours: {subtract: [[scenario, table14_tests5_10, test 8, tracking only, n_switches], [scenario, table14_tests5_10, test 8, tracking + tail, n_switches]]},
         why: as test 7}
      - {id: table15_test9_settling, reference: "Table 15, test 9", quantity: improvement in settling time, unit: ms, thesis: 208,
         ours: {subtract: [[scenario, table14_tests5_10, test 9, tracking only, settling_time_ms], [scenario, table14_tests5_10, test 9, tracking + tail, settling_time_ms]]},
         why: a two-speed polyline chosen here (the thesis's is not stated)}
      - {id: table15_test9_switches, reference: "Table 15, test 9", quantity: reduction in switches, unit: switches, thesis: 28,
         ours: {subtract: [[scenario, table14_tests5_10, test 9, tracking only, n_switches], [scenario, table14_tests5_10, test 9, tracking + tail, n_switches]]},
         why: as test 9}
      - {id: table15_test10_settling, reference: "Table 15, test 10", quantity: improvement in settling time, unit: ms, thesis: 239,
         ours: {subtract: [[scenario, table14_tests5_10, test 10, tracking only, settling_time_ms], [scenario, table14_tests5_10, test 10, tracking + tail, settling_time_ms]]},
         why: as test 9}
      - {id: table15_test10_switches, reference: "Table 15, test 10", quantity: reduction in switches, unit: switches, thesis: 5,
         ours: {subtract: [[scenario, table14_tests5_10, test 10, tracking only, n_switches], [scenario, table14_tests5_10, test 10, tracking + tail, n_switches]]},
         why: as test 9}

  - id: tracking
    title: Tracking a moving object (§6.5, Table 16)
    text: >
      §6.5 test 1: the camera matches an object moving at 8 deg/s during a 35 ms VGA
      exposure, then settles with the vibration-suppression tail; the object's image is
      comparable with the reference (Table 17: mean peak gradient 213.79 vs 231.08). Ours: the
      tracking_8deg_s scenario on the 3rd-order model; the object's residual motion in the
      exposure is the RMS error in degrees.
    figures:
      # No row for the RMS error in the exposure: §6.5 states no number for it ("no significant
      # blurriness is observed", l. 1792); its only figures are Table 17's gradient peaks
      # (213.79 tracked vs 231.08 reference vs 115.79 object in motion), which need a rendered
      # checkerboard we do not compute.
      - id: s65_vs_pwm
        reference: "§6.5 test 1 (Table 16), as claimed in §6.6"
        quantity: RMS error of open-loop PWM / of the proposed command (35 ms exposure)
        unit: "-"
        thesis: "> 1"
        ours: {divide: [[scenario, tracking_8deg_s, constant_velocity 80 ms, open-loop PWM, rms_error_deg],
                        [scenario, tracking_8deg_s, constant_velocity 80 ms, proposed (tracking + tail), rms_error_deg]]}
        why: "the thesis's summary says it of the Table 13 profiles ('the proposed method exhibits better RMS position errors than the classical method'); ours for the §6.5 test 1 motion, exact 3rd-order model"
