# lunarnav study configuration. Every key, its unit, default and allowed range:
# config/README.md (generated from workflow/schemas/config.schema.yaml, the one home of
# the defaults). Engineering units here (hours, Hz, degrees, deg/h, ppm, milli-g,
# arcsec); SI inside. A bad value stops the run before any job with one line naming the
# key. Names of scenarios, tracks and sweeps become file names: letters, digits, '-',
# '_', '.' (at most 64), distinct in more than letter case.
#
# Your own study: `snakemake --configfile my.yaml` MERGES my.yaml into this file (it can
# change or add scenarios and sweeps, not remove them); add --replace-workflow-config to
# run my.yaml alone.

# Master seed. History k of every scenario draws from
# numpy SeedSequence(seed, spawn_key=(k, stream)): bit-identical in any batch split.
seed: 214354

# The paper's metric (the largest |error| of its 20 histories) is itself random: rule
# `maxima` propagates this many histories per scenario and track (keeping only each
# history's maximum) and reports the spread of the maximum over studies of the
# scenario's size (results/tables/<scenario>/maxima.csv). 0 skips it.
maxima_histories: 1000

# t = 0 of every scenario (UTC). NetCDF time is "seconds since" this instant. The
# Moon-centred inertial frame coincides with the Moon-fixed frame at t = 0.
epoch: "2006-05-01T00:00:00Z"

# Resources: before any job the workflow prints, per scenario and sweep, the estimated
# disk, peak memory per job and job count, and refuses what exceeds the limits (defaults
# in config/README.md: 50 GB of disk, 8 GB per job, 20,000 jobs). On a bigger machine:
#   limits: {disk_gb: 500, memory_gb_per_job: 64, jobs: 200000}
# or print the estimate but run anyway:
#   limits: {enforce: false}

# Optional: override track presets (circle, straight, static) or define named tracks
# built on one, e.g.
#   tracks:
#     cruise: {preset: straight, speed_profile: trapezoid, ramp_time_s: 600}
tracks:
  # Mission preset viper-like (issue 29; docs/aiding.md, mission presets; the other presets are
  # opt-in in config/extras.yaml): a VIPER-class drive at Mons Mouton (85.4 S, 31 E), 0.2 m/s in
  # ~100-m legs with a stop after each (VIPER's planned <= 0.2 m/s: NASA-sourced press, V
  # secondary; planetary rovers stop about every 110 m: Kilic et al., V), one 6-h driving shift
  # of 2.75 km one way: 26 stops of 280 s at rest (20-s ramps, U: a choice for imaging and
  # ground-in-the-loop planning), 500 s at 0.2 m/s between them (the first leg 790 s). The
  # radius is half the path: 2752.4 m / (2 R_MOON) = 0.045385 deg.
  viper-like: {preset: leg, center_lat_deg: -85.4, center_lon_deg: 31.0, radius_deg: 0.045385, duration_h: 6, speed_profile: trapezoid, ramp_time_s: 60, stops: {every_s: 800, for_s: 280, ramp_s: 20}}

scenarios:
  # NASA/TM-2006-214354 (Welch & Connolly 2006), figures 3 and 4: both tracks, 20
  # noise histories, the best-case IMU of tables 1-3, 6 h at 1 Hz, the rover known
  # to be on the surface.
  paper:
    tracks: [circle, straight]
    histories: 20
    imu: paper-best-case
    duration_h: 6
    rate_hz: 1
    vertical: surface
    histories_per_job: 10
    # How the errors are stored (lunarnav.io.storage, docs/dataset.md); the defaults:
    # archive: {dtype: float32, codec: zlib, level: 1, shuffle: true, store_every_s: 10,
    #           significant_digits: null, variables: [position_error, velocity_error, attitude_error]}
    sky: true

  # ---- anywhere on the Moon: the paper's IMU and tracks at new sites ----
  # Epochs picked by computing the Earth's elevation (lunarnav.sky.geometry.earth_elevation, DE421 +
  # IAU-2009 libration; hourly over January 2026): at the south pole it peaks at +6.45 deg
  # on 2026-01-28 13 h and bottoms at -6.95 deg on 2026-01-14 21 h. Over each 6-h run below
  # (from the pole itself; the rover, 15 km away, sees it up to 0.5 deg higher or lower):
  #   2026-01-28T10:00Z  south pole +6.44..+6.45 deg, Connecting Ridge +6.05..+6.06 deg,
  #                      far side -83.2 deg
  #   2026-01-14T18:00Z  south pole -6.95 deg, Connecting Ridge -7.34 deg (Earth set)
  # The paper's own epoch (2006-05-01) has the Earth at +81 deg from (0 N, 0 E).
  south-pole-earth-up:       # a circle round the pole; a straight out-and-back through it
    tracks: [circle-south-pole, straight-south-pole]
    epoch: "2026-01-28T10:00:00Z"
    sky: true
  # The same sites a fortnight earlier (Earth set) and on the far side are opt-in:
  # config/extras.yaml (south-pole-earth-down, far-side).

  # The mission scorecard of the default run (aiding case viper-like): the paper's IMU (U:
  # VIPER's IMU is not published), the Sun 4.9-5.0 deg up over the drive at this epoch (the
  # same as south-pole-earth-up's). Two histories for the scenario's own products; the
  # 100-history Monte Carlo of the aided filter is opt-in (config/extras.yaml).
  viper-like:
    tracks: [viper-like]
    duration_h: 6
    histories: 2
    histories_per_job: 2
    epoch: "2026-01-28T10:00:00Z"
    imu: paper-best-case
    imu_study: false          # its scorecard only: no IMU Monte Carlo products (extras adds them)
  # ---- terrain at the south pole (issue 27 item 6; docs/sites.md, terrain cases) ----
  # The highest cell near Connecting Ridge: the highest cell of the shipped 200-m south-pole
  # grid (lunarnav.terrain.bundled.sites()["connecting-ridge"]: 89.44004 S, 223.09085 E =
  # -136.90915 E, 1873 m above the 1737.4-km sphere), a 152-m circle round it (radius
  # 0.005 deg, one lap in 2 h, 0.13 m/s), 2 h from 2026-01-21T18:00Z, when the Earth's centre
  # is 0.97-1.10 deg below the smooth sphere's horizon there but above the summit's skyline
  # (toward the Earth, azimuth 132 deg in the grid frame, the 2-m mask at the highest cell lies
  # at -1.57 deg; a lone 1875-m peak would dip to -2.66 deg; DE421, lunarnav.sky.terrain_sky):
  # on the circle the summit's own shoulder hides it part of the lap. Terrain:
  # the shipped LOLA LDEM_4 + 200-m grid (dem: south-pole; the 40-m grid's 100-140 m offset
  # would make a false ramp at its seam), the centre of the Earth's and the Sun's discs, the
  # antenna 2 m above the DEM, a mask every 100 m of track (9.5 per lap: a source's visibility
  # changes only at a mask point, so the shares step by ~11 % of the lap). Its smooth twin is
  # the same scenario with terrain: none (the sphere R = 1737.4 km); results/sky/terrain-pairs.csv
  # and the aiding REPORT set the two side by side. 2 histories: the cube is not what the
  # case is for (its aiding cases are covariance analyses).
  ridge-summit-terrain:
    tracks:
      circle-ridge-summit: {preset: circle, center_lat_deg: -89.44004, center_lon_deg: -136.90915,
                            radius_deg: 0.005, duration_h: 2}
    histories: 2
    histories_per_job: 2
    duration_h: 2
    epoch: "2026-01-21T18:00:00Z"
    sky: true
    imu_study: false          # sky files and aiding cases only (no IMU Monte Carlo products)
    terrain: {dem: south-pole, disc: centre, antenna_height_m: 2, mask_spacing_m: 100}
  ridge-summit-smooth:
    tracks:
      circle-ridge-summit: {preset: circle, center_lat_deg: -89.44004, center_lon_deg: -136.90915,
                            radius_deg: 0.005, duration_h: 2}
    histories: 2
    histories_per_job: 2
    duration_h: 2
    epoch: "2026-01-21T18:00:00Z"
    sky: true
    imu_study: false
    terrain: none

  # Chelmins, Welch, Sands, Nguyen 2009 (NASA/TM-2009-215593), the set-up of the aiding case
  # chelmins-2009: the paper's IMU and tracks at 89.5 S for 1 h (their result is at 5 min),
  # 100 histories so that the aided filter's Monte Carlo replays its own cube.
  chelmins-2009:
    tracks:                  # the paper's two tracks centred at 89.5 S
      circle-chelmins: {preset: circle, center_lat_deg: -89.5}
      straight-chelmins: {preset: straight, center_lat_deg: -89.5}
    histories: 100
    histories_per_job: 100
    imu: paper-best-case
    duration_h: 1
    rate_hz: 1
    vertical: surface

# Parameter sweeps (lunarnav.study.sweeps): a grid of variations of a base scenario, one job
# per point -> results/sweeps/NAME/points/<label~value/...>.nc, then summary.{nc,csv,png}.
# grid: PARAM: [values] (cross product); PARAM is a scenario key (imu, speed_profile,
# rate_hz, vertical, histories, duration_h, ...) or imu.<engineering key>; each value
# must lie in that key's range. Optional: tracks (the tracks of every point) and fixed
# (values set on every point, not swept). Values such as 1e-3 (a string in YAML 1.1)
# are read as numbers.
sweeps:
  # LinCov: 6-h horizontal error against gyro bias drift, one line per accelerometer
  # bias (0.1x, 1x, 10x the paper's 0.06 milli-g), the rest of the paper's IMU kept.
  imu-grades:
    base: paper
    method: lincov
    grid:
      imu.gyro_bias_deg_per_h: [0.001, 0.01, 0.1, 1]
      imu.accel_bias_mg: [0.006, 0.06, 0.6]
  # LinCov: the paper's IMU, the two grade presets and the real products (datasheet values,
  # lunarnav.core.imu.presets) on the paper's tracks: 6-h error against the IMU.
  imu-products:
    base: paper
    method: lincov
    grid:
      imu: [paper-best-case, navigation-grade, tactical-grade, hg9900, hg1700, stim300, lrv-directional-gyro, consumer-mems]

  # More sweeps (speed profiles; the aided filter against the number of relay satellites
  # and the beacon mast; LinCov against site latitude) and the Connecting Ridge scenario are opt-in:
  # config/extras.yaml (snakemake --cores 2 --configfile config/extras.yaml).

# One job per sweep (all its points, one after the other) rather than one per point (the
# schema's default, for a cluster): the same point files, each job's ~2-s start-up paid once
# per sweep instead of once per point (20 jobs -> 2 in the default run).
sweep_jobs: sweep

# One job per scenario for each of the rules tracks, noise, lincov, cube and figures (its
# tracks one after the other) rather than one per track (the schema's default, for a
# cluster): the same files, each job's ~2.5-s start-up paid once per scenario instead of
# once per track (30 jobs -> 15 in the default run).
track_jobs: scenario

# ---- sky geometry (lunarnav.sky.geometry, lunarnav.study.sky_config) ----
# Sources seen from every track of the scenarios with `sky: true`, written to
# results/sky/<scenario>/<track>.nc (azimuth, elevation, range, range_rate, visible) with a
# visibility timeline; results/sky/earth-elevation-month.png shows the Earth over a month.
sky:
  month_start: "2026-01-01T00:00:00Z"
  month_sites: [south-pole, connecting-ridge, far-side]
  sources:
    earth: {kind: earth, mask_deg: 0}       # geometric horizon (a 5-deg terrain case: mask_deg: 5)
    sun: {kind: sun, mask_deg: 0}
    # DSN 70-m antennas (ITRF2005, aiding-anchors sec. 1); the station must see the rover above
    # station_mask_deg (10 deg analysis mask; the antennas' mechanical limit is about 6 deg)
    dss14: {kind: dsn, station: DSS-14, mask_deg: 0, station_mask_deg: 10}
    dss43: {kind: dsn, station: DSS-43, mask_deg: 0, station_mask_deg: 10}
    dss63: {kind: dsn, station: DSS-63, mask_deg: 0, station_mask_deg: 10}
    # 12 satellites in 12-h frozen ELFO (NAVIGATION navi.613, table 1): a 6143 km, e 0.6,
    # i 51.7 deg, w 90 deg; also navi613-8, navi613-16, ely-elfo-3 or one under constellations.
    # propagator: two-body (closed form) | j2 | j2+earth (the Earth moves them 35 km in 6 h)
    # epoch: the elements' epoch (the south-pole Earth-up run). The sky of another epoch
    # starts from the elements carried there by the secular J2 + Earth rates
    # (lunarnav.sky.orbits): the Earth-down run, a fortnight earlier, sees the node 5 deg
    # away and another phase; the paper's 2006 epoch sees a hypothetical constellation
    # carried back 19.7 years (a real one is station-kept). Without epoch, every scenario
    # starts from the same elements.
    relay: {kind: relay, constellation: navi613-12, propagator: j2+earth, mask_deg: 5,
            occultation_margin_km: 0, epoch: "2026-01-28T10:00:00Z"}
    # beacon at the lunar module = the track's start point; heard within the radio horizon
    # sqrt(2 R h_beacon) + sqrt(2 R h_rover) = 5.27 km for two 2-m masts
    beacon: {kind: beacon, mast_m: 2, rover_antenna_m: 2}
  constellations: {}

# Radiometric aiding (lunarnav.study.aiding_config, lunarnav.aiding.trades.trades): navigation
# architectures imu, radio-earth, radio-constellation, radio-beacon, imu+earth,
# imu+constellation, imu+beacon, imu+all -> results/aiding/<case>/. Engineering units.
# Defaults and their sources (lunarnav.aiding.models.measurements names each publication; V read
# in the source, C computed, U unverified):
#   links.dsn: range_m 1 (U; LRO spec 10 m, LP weights 2 m: V), bias_m 2 redrawn at each
#     pass (bias_model pass, U), range_rate_mm_s 0.1 at 60 s (DSN 810-005, U), interval_s 60,
#     elevation_mask_deg 0 (rover-side geometric horizon; the DSN side sees the Moon >97 %
#     of the time, C).
#   links.relay: range_m 1 receiver noise (U) + a signal-in-space error per satellite that
#     grows with the age of the navigation message (bias_model message-age): bias_m 1 after
#     an upload (U), bias_growth_m_sqrt_h 3.2 (ATLAS navi.701: 20 m at the 95th percentile
#     after 10 h and the 99th after 6 h, V; both fit sqrt(age), C), upload_interval_h 3
#     (Iess et al. navi.713, V); mean over the cycle 4.1 m (navi.613's UERE 3.86 m, V);
#     sat_clock_m 0 (inside the SISE figure); range_rate_mm_s 5 (U), interval_s 10 (U),
#     elevation_mask_deg 5 (navi.613, V). bias_model constant with bias_m 10 is the earlier,
#     optimistic default.
#   links.beacon: range_m 1 (U), bias_m 0.2 survey (DLCNS class, V), interval_s 1,
#     elevation_mask_deg -90 (the radio horizon decides), min_range_m 200 (near the mast the
#     range is height-dominated and too nonlinear for the linearised filter; U, a modelling
#     choice); mast_m 10, rover_antenna_m 2 -> 8.5 km line of sight on a smooth sphere (C).
#   clock: h0 8e-20, h_minus2 4e-23 (OCXO class, Brown & Hwang, U); bias_m 300, drift_m_s 3.
#   relay: 8 satellites, a_km 6143, e 0.6, inc_deg 51.7, argp_deg 90 (Stanford LNCSS, V).
#   earth: sub-Earth point of the synthetic geometry (libration +-7 deg); the south-pole
#     Earth-up/down cases use -6.8 / +6.8 deg (the sub-Earth latitude range of 2026 from DE421, C).
aiding:
  output_interval_s: 60
  converge_threshold_m: 10
  cases:
    # The paper's site (0 N, 0 E) at the paper's epoch (the Earth at +81 deg): ephemeris
    # geometry of the sky: block (DSS-14/43/63, the navi613-12 constellation, a beacon at the
    # start); Monte Carlo of imu+all on the circle: 100 histories replayed from the paper cube.
    paper:
      scenario: paper
      geometry: sky
      initial: known         # the paper's start: position, velocity and attitude exact
      montecarlo: {histories: 100, architectures: [imu+all], tracks: [circle]}
    # The rover's own sensors (lunarnav.aiding.models.rover) at the paper's site and the south pole:
    # wheel odometry, the non-holonomic constraint, Sun heading (the Sun from the ephemeris at
    # the scenario's epoch), visual odometry, and with the relays. Covariance analysis only.
    # Each drive starts as a rover's does (initial: auto -> honest, lunarnav.study.rover_start):
    # at rest (velocity to one ZUPT), levelled on the accelerometers, heading by gyrocompassing
    # for 1 h at the equator or from a Sun fix at the pole; the summary names the start.
    rover-paper:
      scenario: paper
      geometry: sky
      architectures: [imu, imu+odometry, imu+odometry+nhc, imu+odometry+nhc+sun, imu+vo+sun, imu+vo+sun+constellation]
    rover-south-pole:
      scenario: south-pole-earth-up
      geometry: sky
      architectures: [imu, imu+odometry, imu+odometry+nhc, imu+odometry+nhc+sun, imu+vo+sun, imu+vo+sun+constellation]
    # The sky helper's sites and epochs (Earth up / Earth set at the south pole, far side).
    south-pole-earth-up:
      scenario: south-pole-earth-up
      geometry: sky
      # A landing-site prior: 30 m 1-sigma (the ISECG landing requirement of 90 m 3-sigma,
      # quoted in the ELFO literature, V secondary). The sensitivity table puts beside the
      # realistic default (message-age SISE, landing-site prior) the optimistic bound of the
      # earlier default (a 10-m random-constant SISE per satellite, a known start) and the
      # other published SISE figures.
      initial_position_sigma_m: 30
      sensitivity:
        architecture: imu+constellation
        at_s: 21600
        variants:
          "optimistic bound: 10-m constant SISE per satellite, known start (the earlier default)": {links.relay.bias_model: constant, links.relay.bias_m: 10, initial_position_sigma_m: 0}
          "10-m constant SISE per satellite, landing-site prior": {links.relay.bias_model: constant, links.relay.bias_m: 10}
          "known start (0 m), message-age SISE": {initial_position_sigma_m: 0}
          "Iess et al. growth, 9.7 m at 3 h (5.6 m/sqrt(h))": {links.relay.bias_growth_m_sqrt_h: 5.6}
          "navi.613 UERE 3.86 m as a random constant": {links.relay.bias_model: constant, links.relay.bias_m: 3.86}
          "Gauss-Markov SISE 10 m, tau 1 h": {links.relay.bias_model: gauss-markov, links.relay.bias_m: 10, links.relay.bias_tau_s: 3600}
    # Mission viper-like, the default run's mission scorecard (covariance analysis; its Monte
    # Carlo of 100 histories is opt-in: config/extras.yaml): which sensor set keeps the drive
    # within 1 % of the distance driven (3 sigma, worst point: the scorecard), and what single
    # change breaks it (the sensitivity table, in the scorecard's words).
    viper-like:
      scenario: viper-like
      geometry: sky
      # VIPER's own suite (stereo NavCams, wheels; IMU and star tracker not published: U).
      architectures: [imu, imu+odometry+nhc, imu+odometry+nhc+zupt+zaru, imu+odometry+nhc+zupt+zaru+sun, imu+odometry+nhc+zupt+zaru+star, imu+vo+nhc+zupt+zaru+sun, imu+vo+nhc+zupt+zaru+star]
      # Wheel slip, a default hazard of the rover presets (issue 29 item 6; lunarnav.aiding.models.rover):
      # bursts over-reading by 21 % of the speed (V as a magnitude: the wheel-slip errors MER's
      # incremental bundle adjustment corrected were "as large as 21 %", Li et al.; MER saw up to
      # 125 % on slopes, Maimone, Cheng & Matthies 2007, V), 60 s each (12 m at 0.2 m/s: a slope
      # or a crater rim, U), one an hour (U: no published burst statistics), known to the filter
      # as a white inflation of its odometer variance (optimistic over a burst: docs/aiding.md).
      rover: {odometer_slip_bursts_per_h: 1, odometer_slip_burst_s: 60, odometer_slip_fraction: 0.21, odometer_slip_in_filter: true}
      # Single changes to the set that keeps the drive within 1 % (VO + star tracker), with the
      # worst point up to the end of the shift (the sensitivity table; the scorecard's words).
      sensitivity:
        architecture: imu+vo+nhc+zupt+zaru+star
        at_s: 21600
        variants:
          "no star fixes after the start (Sun exclusion 90 deg: the tracker blinded)": {rover.star_sun_exclusion_deg: 90}
          "MEMS-class IMU (STIM300)": {imu: stim300}
          "VO error 2 % per baseline (the ExoMars class)": {rover.vo_fraction: 0.02}
          "VO drop-outs on 5 % of the baselines (MER: 95-97 % converged)": {rover.vo_dropout: 0.05}
          "heading prior 5 deg (configured)": {initial_heading_sigma_deg: 5}
    # The terrain case and its smooth twin (scenarios ridge-summit-terrain/-smooth): the DSN
    # stations, relays and beacon of the sky block against the terrain's skyline (a source's
    # mask_deg a margin above it) or the sphere's horizon, and the Sun heading only where the
    # terrain does not hide the Sun. The links' own geometric masks are opened (-90 deg) so
    # that the sky decides in both (the relays keep their 5 deg, above the skyline or the
    # horizon). Covariance analysis; each drive starts honestly (a Sun fix at the pole).
    ridge-summit-terrain:
      scenario: ridge-summit-terrain
      geometry: sky
      links: {dsn: {elevation_mask_deg: -90}, relay: {elevation_mask_deg: -90}}
      architectures: [imu, imu+earth, imu+constellation, imu+all, imu+odometry+nhc+sun, imu+odometry+nhc+sun+constellation]
    ridge-summit-smooth:
      scenario: ridge-summit-smooth
      geometry: sky
      links: {dsn: {elevation_mask_deg: -90}, relay: {elevation_mask_deg: -90}}
      architectures: [imu, imu+earth, imu+constellation, imu+all, imu+odometry+nhc+sun, imu+odometry+nhc+sun+constellation]
    # south-pole-earth-down and far-side: opt-in with their scenarios (config/extras.yaml).
    # Chelmins et al. 2009 (NASA/TM-2009-215593): two satellites, one surface terminal
    # and an IMU from a 100-m a-priori position; ~1 m after 5 min (V, the abstract: the
    # only part of the TM found, so every other assumption is ours and is named here).
    # The scenario chelmins-2009 (the paper's IMU and tracks at 89.5 S, 1 h, 100 histories)
    # with the Earth below the horizon, two ELFO relays near aposelene over the pole (two
    # satellites in view at 44 deg elevation, east and west of the rover) and the terminal
    # 1 km north of the start, so that the three lines of sight span the horizontal plane.
    # Their unknowns, chosen here: noise-only satellite ranges (no signal-in-space bias), 1 m
    # at 1 Hz for the relays and the terminal, every terminal range used (min_range_m 0).
    # The sensitivity table (results/aiding/chelmins-2009/sensitivity.csv, in the REPORT)
    # puts each choice back to the study default and shows what it moves.
    chelmins-2009:
      scenario: chelmins-2009
      initial_position_sigma_m: 100
      earth: {sub_earth_lat_deg: 6.8}
      relay: {satellites: 2, phase_deg: 180}
      beacon: {north_km: 1}
      links:
        relay: {bias_m: 0, bias_model: constant, interval_s: 1}
        beacon: {min_range_m: 0}
      architectures: [imu, radio-constellation, radio-beacon, imu+constellation, imu+beacon, imu+all]
      # Its Monte Carlo (100 histories replayed from the chelmins-2009 cube, imu+all on the
      # circle; about 20 s wall, 40 s CPU) is opt-in: config/extras.yaml.
      # Each of our choices put back to the study default (or another named value), one at
      # a time: the horizontal sigma of imu+all at 5 min on the first track.
      sensitivity:
        architecture: imu+all
        at_s: 300
        variants:
          "signal-in-space error growing with the message age (study default)": {links.relay.bias_model: message-age, links.relay.bias_m: 1}
          "signal-in-space bias 10 m per satellite (constant; the earlier default)": {links.relay.bias_m: 10}
          "signal-in-space bias 3.86 m per satellite (navi.613 UERE)": {links.relay.bias_m: 3.86}
          "relay pseudoranges every 10 s (study default)": {links.relay.interval_s: 10}
          "terminal at the start (north_km 0)": {beacon.north_km: 0}
          "terminal at the start, unused within 200 m (study default)": {beacon.north_km: 0, links.beacon.min_range_m: 200}
          "terminal 3 km north": {beacon.north_km: 3}
          "terminal survey bias 0 (0.2 m default)": {links.beacon.bias_m: 0}
          "ranges 0.1 m (1 m default)": {links.relay.range_m: 0.1, links.beacon.range_m: 0.1}
          "a-priori position 10 m (100 m)": {initial_position_sigma_m: 10}
          "tactical-grade IMU": {imu: tactical-grade}
          "perfect IMU": {imu: perfect}
          "all study defaults now (terminal at the start, message-age SISE, relays every 10 s, min_range 200 m)": {beacon.north_km: 0, links.relay.bias_model: message-age, links.relay.bias_m: 1, links.relay.interval_s: 10, links.beacon.min_range_m: 200}
          "all earlier study defaults (terminal at the start, SISE 10 m constant, relays every 10 s, min_range 200 m)": {beacon.north_km: 0, links.relay.bias_m: 10, links.relay.interval_s: 10, links.beacon.min_range_m: 200}
