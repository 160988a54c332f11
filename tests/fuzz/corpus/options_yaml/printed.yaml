pipeline:  # what runs
  use_radar: true  # run the radar front-end on radar.csv when present
  use_events: true  # run the event front-end on the events when present
  run_smoother: true  # fuse into twist.csv (false: front-ends only)
  radar_plain_lsq: false  # baseline: plain least squares on every detection
  min_doppler_sigma: 0.01  # floor of a radar's stated Doppler noise [m/s]
  event_chunk: 262144  # events read per chunk (bounds memory)
  seed: 1  # RANSAC seed; scan k uses seed + k
  progress: true  # progress bar on stderr for long sequences
radar:  # radar front-end (per scan)
  inlier_sigma: 3  # RANSAC inlier gate |r_i| <= inlier_sigma * s_i
  refit_sigma: 4  # gate of the refit (wider: trimming at 3 s_i biases)
  success_probability: 0.999  # chance that one sample is all inliers
  min_iterations: 8  # RANSAC samples drawn at least
  max_iterations: 200  # RANSAC samples drawn at most
  min_inliers: 6  # fewer inliers: refuse
  min_inlier_fraction: 0.1  # inliers / detections below this: refuse
  max_condition: 10000  # refuse a worse-conditioned information
  min_sample_det: 0.001  # skip minimal samples of smaller |det|
  max_speed: 150  # faster hypotheses are absurd [m/s]
  min_range: 0.05  # a closer detection makes the scan invalid [m]
  zero_velocity_test: true  # test v = 0 before RANSAC
  zero_velocity_fraction: 0.5  # share of tiny |d| to try v = 0
  zero_velocity_chi2: 0.999  # keep v = 0 inside this chi-square quantile
  refit_iterations: 5  # most IRLS steps on the final inliers
  reclassify_passes: 2  # most regates with the refit v
  loss: huber  # robust loss of the refit (none, huber, cauchy)
  loss_scale: 2.5  # loss knee in units of s_i
  planar_when_flat: true  # all z == 0: solve as a 2-D radar
  inflate_covariance: false  # scale s_i^2 by chi2 / dof when above 1
events:  # event front-end
  route: normal_flow  # general or the paper's (normal_flow, epipolar)
  output_rate_hz: 500  # one estimate per slice of 1 / rate [Hz]
  fits_per_slice: 1500  # plane-fit budget per slice
  fit_delay_ns: 4000000  # fit delay until the speed is known, or fixed [ns]
  fit_delay_px: 2  # adaptive delay: edge travel; 0: fixed [px]
  max_fit_delay_ns: 50000000  # clamp of the adaptive delay [ns]
  refractory_px: 3  # adaptive SAE refractory; 0: fixed [px]
  max_refractory_ns: 30000000  # clamp of the adaptive refractory [ns]
  patch_size_px: 60  # patches sharing an inverse depth [px]
  solve_slices: 3  # slices of flows in each solve
  velocity_timeout_ns: 200000000  # older linear velocity: v = 0 [ns]
  warm_start: true  # seed with the previous w
  consistency_scale: true  # scale covariances by the estimates' own consistency
  consistency_time_constant_ns: 500000000  # its averaging time [ns]
  sae:  # surface of active events
    window_ns: 100000000  # fixed window: older entries are stale [ns]
    adaptive: false  # adapt the window to the event rate
    events_per_pixel: 0.5  # adaptive: events per pixel the window holds
    min_window_ns: 2000000  # adaptive: lower clamp [ns]
    max_window_ns: 50000000  # adaptive: upper clamp [ns]
    rate_time_constant_ns: 5000000  # adaptive: rate smoothing [ns]
    refractory_ns: 5000000  # drop a pixel's events this soon after its last [ns]
  plane:  # local plane fit
    radius: 1  # 1: 3x3 neighbourhood, 2: 5x5 [px]
    method: ransac  # robust fit (trim, ransac)
    min_support: 0  # inliers needed, the event included; 0: 6 (3x3) or 10 (5x5)
    threshold_ns: 200000  # residual threshold, time part [ns]
    threshold_px: 0.5  # residual threshold along the flow [px]
    max_hypotheses: 64  # ransac: planes tried (all pairs of a 5x5: 276)
    min_speed_px_s: 2  # slower fits refused (stale) [px/s]
    max_speed_px_s: 20000  # faster fits refused (flat) [px/s]
    prior_sigma_ns: 100000  # prior timestamp noise [ns]
    prior_dof: 2  # its weight in degrees of freedom
    relative_sigma: 0  # model error of g, fraction of |g|
  solver:  # angular-velocity solve
    loss: cauchy  # robust loss (none, huber, cauchy)
    loss_scale: 2.5  # loss width in (robustly scaled) sigmas
    robust_scale: true  # MAD scale of the residuals
    huber_iterations: 3  # convex warm-up (no robust start)
    ransac_hypotheses: 40  # LMedS start hypotheses; 0: none
    ransac_score_flows: 400  # flows scoring a hypothesis
    seed: 1  # hypothesis sampling
    max_iterations: 20  # IRLS iterations in all
    tolerance: 1e-07  # stop when |dw| is below [rad/s]
    min_flows: 30  # fewer flows (patches, epipolar): refuse
    max_condition: 1e+08  # refuse worse-conditioned systems
    min_speed: 0.001  # epipolar: refuse below this |v| [m/s]
    min_patch_flows: 2  # epipolar: flows per full flow
    max_patch_condition: 1000  # epipolar: near-parallel normals
    inverse_depth_prior_sigma: 1  # prior N(0, sigma^2) on rho; 0: none [1/m]
    scale_covariance: true  # scale by sigma0^2; false: trust cov_g
    jackknife_blocks: 4  # B x B block jackknife inflation; <= 1: off
smoother:  # continuous-time fixed-lag smoother
  knot_spacing_ns: 20000000  # dt of both splines (1 ms .. 10 s) [ns]
  window_knots: 20  # active knots per spline (two more than a segment)
  history_knots: 200  # marginalised knots kept for queries
  update_rate_hz: 20  # update cadence in data time; 0: always due [Hz]
  output_rate_hz: 200  # rate of output samples; 0: none [Hz]
  output_covariance: true  # 6x6 covariance of output samples
  weights: covariance  # front-end covariances or fixed weights (covariance, fixed)
  radar_weight: 400  # fixed: weight of a radar velocity residual
  angular_weight: 800  # fixed: weight of an angular residual
  jerk_noise_linear: 3  # white-jerk prior on v_B; 0: none [m/s^3/sqrt(Hz)]
  jerk_noise_angular: 1000  # white-jerk prior on w_B; 0: none [rad/s^3/sqrt(Hz)]
  estimate_time_offsets: false  # estimate the camera clock offset
  estimate_radar_time_offsets: false  # also those of the radars
  reference_radar: 0  # its clock is the time base
  time_offset_prior_sigma_ns: 10000000  # prior on an estimated offset [ns]
  tightly_coupled: false  # Doppler and normal-flow residuals
  inverse_depth_init: 0.2  # when a patch's depth cannot be solved [1/m]
  inverse_depth_prior_sigma: 0  # prior around the initial inverse depth; 0: none [1/m]
  loss: cauchy  # robust loss on the measurement residuals (none, huber, cauchy)
  loss_scale: 3  # loss knee, in whitened residual units
  max_gap_ns: 1000000000  # a longer silence restarts the smoother [ns]
  max_iterations: 20  # Ceres iterations per update
  function_tolerance: 1e-12  # Ceres relative cost change to stop
  observability_eps: 1e-10  # eigenvalue of the scaled information deemed zero
