# Opt-in additions to config/config.yaml: a --configfile deep-merges into it, so
#
#   snakemake --cores 2 --configfile config/extras.yaml
#
# runs the default study plus what is below (247 more jobs, 373 in all, as `snakemake -n -F`
# counts them on 2026-12-25; on 2026-12-15 the 206 jobs of that day took 6 min 48 s on 2 idle
# cores from an empty results/; with a target, put the target before --configfile, which
# takes every word after it as a file). They are not in the default run to keep it to a few
# minutes on 2 cores.

# Rover anchor cases (lunarnav.study.rover_anchors, which names every assumption; theirs
# beside ours: benchmarks/rover.py): an Apollo 16 LRV-class traverse and a Yutu-class VO rover.
tracks:
  lrv-apollo16: {preset: straight, center_lat_deg: -8.97, center_lon_deg: 15.50, radius_deg: 0.07420024398781813, azimuth_deg: 180, duration_h: 1.5, speed_profile: trapezoid, ramp_time_s: 60}
  yutu: {preset: straight, center_lat_deg: 44.12, center_lon_deg: -19.51, radius_deg: 0.0009398697571790297, duration_h: 0.6333333333333333, speed_profile: trapezoid, ramp_time_s: 60}
  # ---- Mission presets (issue 29; docs/aiding.md, mission presets). viper-like is the default
  # run's (config/config.yaml); these are opt-in. Tags as in config/config.yaml: V read in the
  # source named, U unverified (a choice of ours), C computed. Each drives one leg-and-stop
  # profile: n moves with a rest window between them (ZUPT and ZARU while stopped), the same
  # path in the same duration (lunarnav.core.tracks.motion_clock). The stop times and the
  # trapezoid ramps are set so that every move drives at the cited speed: with T the duration,
  # T_d = T - (n - 1)(for_s + ramp_s) the driving time (motion time), r the real-time ramp,
  # ramp_time_s = r T / T_d (the trapezoid runs on motion time), speed = L / (T_d - r) for a
  # leg of length L, 2 L_leg / (T_d - 2 r) out and back, and the k-th stop at
  # k T_d / n + (k - 1)(for_s + ramp_s) + ramp_s / 2 (C; tests/test_mission_presets.py
  # integrates the speed). radius_deg = L / (2 R_MOON) (one way) or L_leg / (2 R_MOON).
  #
  # pragyan-like -- Chandrayaan-3's rover at the Shiv Shakti point (69.373 S, 32.319 E: ISRO's
  # landing site as widely quoted, U: not read here): 1 cm/s (ISRO, V secondary), moves of at
  # most 5 m, the largest DEM the ground builds from one NavCam pair (ISRO via press, V
  # secondary), 101.4 m in all
  # (its odometry at the end of the lunar day: > 100 m, ISRO, V secondary): 21 moves of
  # 4.84 m (the first and last 4.74 m: the 20-s ramps, C), a 1-h stop between moves for the
  # ground's DEM, path planning and uplink (U: ISRO moved it a few times a day; longer parks
  # add the gyro's free heading drift while parked, not run), 20 stops, 22.9 h (C).
  pragyan-like: {preset: leg, center_lat_deg: -69.373, center_lon_deg: 32.319, radius_deg: 0.0016719788311921687, azimuth_deg: 180, duration_h: 22.933333333333334, speed_profile: trapezoid, ramp_time_s: 162.51968503937007, stops: {at_s: [493.809524, 4597.619048, 8701.428571, 12805.238095, 16909.047619, 21012.857143, 25116.666667, 29220.47619, 33324.285714, 37428.095238, 41531.904762, 45635.714286, 49739.52381, 53843.333333, 57947.142857, 62050.952381, 66154.761905, 70258.571429, 74362.380952, 78466.190476], for_s: 3600, ramp_s: 20}}
  # yutu2-like -- Chang'e-4's rover in Von Karman crater (45.457 S, 177.588 E: the landing
  # site as quoted from Liu et al., Nat. Commun. 10:4229 (2019), U: not read here): lunar-day
  # pacing, 22.7 m in one lunar day (the mean of 1,613 m over 71 lunar days, Liu et al., Sci.
  # China Inf. Sci. 63:140901, V: C), at
  # 200 m/h (its designed maximum, press, V secondary; 199.8 m/h here, C), in 5 short legs of
  # 4.76 m (the first and last 4.21 m; U: leg lengths per command are not published) with
  # 4 parks of 6 h (U: the lunar day's parks for science, planning and the noon rest last hours
  # to days; 24 h of mission time here for cost, the IMU running through, ZUPT and ZARU while
  # parked), 24.0 h (C).
  yutu2-like: {preset: leg, center_lat_deg: -45.457, center_lon_deg: 177.588, radius_deg: 0.0003742990085607715, azimuth_deg: 0, duration_h: 24.008055555555554, speed_profile: trapezoid, ramp_time_s: 4029.3240093240092, stops: {at_s: [95.8, 21681.6, 43267.4, 64853.2], for_s: 21480, ramp_s: 20}}
  # ltv-sortie -- a crewed Artemis Lunar Terrain Vehicle sortie from Connecting Ridge (the
  # Artemis III candidate region, lunarnav.core.tracks.SITES): NASA's LTV requirements as
  # published (press, V secondary): 15 km/h (9.3 mph) and at least 20 km (12 miles) or 8 h on
  # one charge; out 10 km and back (a sortie returns to its base: a closed track, the
  # scorecard's caveat applies) at 15 km/h with 4 science stations of 1 h (U: Apollo 16/17
  # stations lasted tens of minutes to an hour), 30-s ramps, 60-s ramps and turn at the far
  # end (U), 5 moves of 3.85-4.1 km, 5.4 h within the 8-h charge (C).
  ltv-sortie: {preset: straight, center_lat_deg: -89.4632, center_lon_deg: -137.49, radius_deg: 0.16488943108404028, azimuth_deg: 90, duration_h: 5.4, speed_profile: trapezoid, ramp_time_s: 237.0731707317073, turn_duration_s: 237.0731707317073, stops: {at_s: [999.0, 5613.0, 10227.0, 14841.0], for_s: 3600, ramp_s: 30}}
  # viper-multiday -- viper-like's shift driven on three Earth days (issue 29 item 3; docs/aiding.md,
  # multi-day traverse): 0.2 m/s in ~100-m legs with a 280-s stop every 800 s (as viper-like:
  # VIPER's planned <= 0.2 m/s, NASA-sourced press, V secondary; a stop about every 110 m, Kilic
  # et al., V; the 280 s U), one 6-h driving shift a day and parked between the shifts for
  # 18 h 5 min (overnight and the ground's planning and communications passes, U: VIPER was
  # to drive with the ground in the loop, ~20 km in ~100 days, V secondary; ground-in-the-loop
  # localisation limits driving to "a few hundred metres" a day, ShadowNav, arXiv 2301.04630,
  # V: 2.7 km a day is the upper end), the IMU running through. Each park replaces the stop
  # slot at the shift's end and the periodic stops inside it (stops: parks_s), so the next
  # shift drives the same cadence; 78 stops, 2 parks, 3 shifts, 54 h (the third shift's end:
  # the track ends moving, not parked). One open leg of 8,156 m (2,719 m a day) from Mons
  # Mouton's viper-like start; the real-time ramp at both ends of the traverse 20 s
  # (ramp_time_s = 20 s x 194400 / 40800 s of motion time), so every move drives 0.2 m/s:
  # 8156 m / (40800 s - 20 s) (C). radius_deg = 8156 m / (2 R_MOON).
  viper-multiday: {preset: leg, center_lat_deg: -85.4, center_lon_deg: 31.0, radius_deg: 0.13448381999214326, duration_h: 54, speed_profile: trapezoid, ramp_time_s: 95.29411764705883, stops: {every_s: 800, for_s: 280, ramp_s: 20, parks_s: [[21600, 65080], [108000, 65080]]}}
  # lrv-traverse -- the Apollo LRV mission is the lrv-apollo16 anchor above (one home:
  # lunarnav.study.rover_anchors; its case below), not a second copy.
  # The polar traverse on terrain (issue 27 item 4; lunarnav.terrain.drape.TRAVERSE, docs/physics.md,
  # tracks on terrain): out and back along 2.4 km between Connecting Ridge and Shackleton on the
  # shipped 40-m grid, azimuth 135 deg, half-sine in 6 h; its height and attitude follow the DEM
  # (smoothed over the 40-m cell; slope 11.6 deg on the DEM, checked at planning against 25 deg).
  # The radius is 1200 m / R_MOON = 0.03957346346016967 deg.
  traverse-connecting-ridge: {preset: straight, center_lat_deg: -89.5498, center_lon_deg: 199.8684, azimuth_deg: 135, radius_deg: 0.03957346346016967, drape: {dem: south-pole}}

scenarios:
  lrv-apollo16:
    tracks: [lrv-apollo16]
    duration_h: 1.5
    histories: 2
    histories_per_job: 2
    epoch: "1972-04-22T16:47:00Z"
    imu: {preset: lrv-directional-gyro, accel_vrw_m_per_s_per_sqrt_h: 10, initial_attitude_arcsec: 3600}
  yutu:
    tracks: [yutu]
    duration_h: 0.6333333333333333
    histories: 2
    histories_per_job: 2
    epoch: "2013-12-20T00:00:00Z"
    imu: stim300
  # viper-like (track, scenario and covariance case in config/config.yaml): 100 histories for
  # the aided filter's Monte Carlo below.
  viper-like:
    histories: 100
    histories_per_job: 50
  # The mission presets' scenarios (tracks above): two histories for the scenario's own
  # products; the aiding cases below run the covariance analysis. IMUs: no rover of these
  # publishes its IMU (U): Pragyan and Yutu-2 a MEMS-class STIM300 (as the yutu anchor), the
  # crewed LTV a tactical HG1700. Epochs: the Sun up over each run (Pragyan 10-14 deg,
  # Yutu-2 37-44 deg, Connecting Ridge 0.3 deg over the sphere's horizon: C, DE421).
  pragyan-like:
    tracks: [pragyan-like]
    duration_h: 22.933333333333334
    histories: 2
    histories_per_job: 2
    epoch: "2023-08-24T00:00:00Z"
    imu: stim300
  yutu2-like:
    tracks: [yutu2-like]
    duration_h: 24.008055555555554
    histories: 2
    histories_per_job: 2
    epoch: "2019-01-04T00:00:00Z"
    imu: stim300
  ltv-sortie:
    tracks: [ltv-sortie]
    duration_h: 5.4
    histories: 2
    histories_per_job: 2
    epoch: "2026-01-28T10:00:00Z"
    imu: hg1700
  # viper-multiday: viper-like's IMU and epoch (the Sun 4.9-5.0 deg up at the start, C, DE421),
  # its scorecard only (no IMU Monte Carlo products).
  viper-multiday:
    tracks: [viper-multiday]
    duration_h: 54
    histories: 2
    histories_per_job: 2
    epoch: "2026-01-28T10:00:00Z"
    imu: paper-best-case
    imu_study: false
  # viper-multiday-mc: the same traverse, IMU and epoch with 20 histories for its aided
  # filter's Monte Carlo (case viper-multiday-mc below; 20, not viper-like's 100: each history
  # is 54 h at 1 Hz, 9 x viper-like's).
  viper-multiday-mc:
    tracks: [viper-multiday]
    duration_h: 54
    histories: 20
    histories_per_job: 20
    epoch: "2026-01-28T10:00:00Z"
    imu: paper-best-case
    imu_study: false
  # The south pole a fortnight before the Earth-up run (the Earth below the horizon) and the
  # far side (no Earth ever), with their aiding cases below.
  south-pole-earth-down:     # the same, a fortnight earlier: the Earth below the horizon
    tracks: [circle-south-pole, straight-south-pole]
    epoch: "2026-01-14T18:00:00Z"
    sky: true
  far-side:                  # (0 N, 180 E): both tracks cross the 180 E meridian; no Earth
    tracks: [circle-far-side, straight-far-side]
    epoch: "2026-01-28T10:00:00Z"
    sky: true
  # Artemis III candidate region (89.46 S, 137.49 W: NASA Lunar Surface Data Book, table
  # A2.1-1), Earth up (+6.05 deg at this epoch). Its IMU-only results equal the south
  # pole's to three digits.
  connecting-ridge:
    tracks: [circle-connecting-ridge, straight-connecting-ridge]
    epoch: "2026-01-28T10:00:00Z"
    sky: true
  # The draped traverse, its first hour with the vertical channel free: the scenario of the
  # DEM-height aiding case (traverse-dem below; the DEM heights hold the vertical there. In
  # surface mode every engine, the aided filter included, holds it to the ground under the truth).
  traverse-connecting-ridge:
    tracks: [traverse-connecting-ridge]
    duration_h: 1
    vertical: free
    histories: 2
    histories_per_job: 2
    epoch: "2026-01-28T10:00:00Z"
  # The draped traverse over its 6 h with the vertical channel held to the ground under the
  # truth (docs/physics.md#surface-mode-terrain; the sphere of the start's radius erred by 37 m
  # with a perfect IMU, the ground 13 um). The paper's IMU: LinCov 1-sigma up 100/196/170 m at
  # 1/3/6 h, the ground's slope (to 9 deg) times 1.3-1.6 km of horizontal error. Its 12 jobs
  # took 43 s of CPU in all (their benchmark files, 2026-12-25, loaded machine).
  traverse-connecting-ridge-6h:
    tracks: [traverse-connecting-ridge]
    histories: 2
    histories_per_job: 2
    epoch: "2026-01-28T10:00:00Z"
  # A window where the terrain hides the Sun (issue 27; docs/sites.md, terrain cases): a rover
  # parked on the flank of Connecting Ridge, the 200-m grid's cell at 89.4748 S, 215.2867 E
  # (-144.7133 E), 1418 m above the 1737.4-km sphere (455 m below the ridge's summit, 2.5 km
  # away), for 6 h from 2026-01-17T12:00Z (DE421). The Sun's centre stays 1.56-1.58 deg
  # above the smooth sphere's horizon the whole window (the sphere sees it throughout), at
  # azimuth 336.7 to 333.7 deg in the grid frame (0.5 deg/h), where a knoll 1.9-2.6 km away
  # sets the skyline: 2.49 deg at the start, 0.26 deg at the end (the DEM's ray at the Sun's
  # own azimuth). So the knoll hides the Sun for the first 2.9 h (by 0.91 deg at the start)
  # and the Sun clears it for the rest (by 1.30 deg at the end): sunlit 51.7 % of the window
  # by its centre, 65.1 % by its upper limb, 100 % on the sphere; a Sun-heading rover
  # (rover.sun_usable) gets no fix until 14:54Z (tests/test_terrain_sun_window.py checks the
  # flags against the ephemeris and the DEM's ray, within the mask's 0.5-deg resolution).
  # Found by a search over the 200-m grid every 2.4 km and 90 days from 2026-01-01 at 5 min
  # (6-h windows with the sphere seeing the Sun above 0.3 deg, the terrain hiding it by more
  # than 0.3 deg for 1.5 h and showing it by more than 0.3 deg for 1.5 h, one crossing; this
  # site had the widest margins). Assumes: the shipped LOLA LDEM_4 + 200-m grid (dem:
  # south-pole; the 200-m grid's interpolation is the terrain, its 10-m-class error not
  # propagated: 10 m at 2 km is 0.3 deg, the crossing moves by ~1 h), the Sun's centre (disc:
  # centre), a camera 2 m above the DEM, no light scattered or reflected by the terrain. Its
  # smooth twin is the same with terrain: none. One mask (a parked rover): the sky of each
  # costs about a second.
  ridge-flank-sun-terrain:
    tracks:
      static-ridge-flank: {preset: static, center_lat_deg: -89.4748, center_lon_deg: -144.7133, duration_h: 6}
    duration_h: 6
    histories: 2
    histories_per_job: 2
    epoch: "2026-01-17T12:00:00Z"
    sky: true
    imu_study: false          # sky files and aiding cases only
    terrain: {dem: south-pole, disc: centre, antenna_height_m: 2, mask_spacing_m: 100}
  ridge-flank-sun-smooth:
    tracks:
      static-ridge-flank: {preset: static, center_lat_deg: -89.4748, center_lon_deg: -144.7133, duration_h: 6}
    duration_h: 6
    histories: 2
    histories_per_job: 2
    epoch: "2026-01-17T12:00:00Z"
    sky: true
    imu_study: false
    terrain: none

sweeps:
  # Monte Carlo, 100 histories: a rover that accelerates, cruises and brakes (the
  # paper's first follow-on study) against constant speed and the paper's half-sine
  # profile, on the straight track.
  speed-profiles:
    base: paper
    method: montecarlo
    tracks: [straight]
    fixed: {histories: 100}
    grid:
      speed_profile: [constant, half-sine, trapezoid]

  # Aided filter (method aiding: the covariance analysis of one architecture of an
  # aiding case; aiding.<key> parameters are the keys of the aiding block,
  # lunarnav.study.aiding_config.parameters()). The Chelmins-2009 set-up at the south pole (1 h):
  # IMU + relays against the number of satellites and the signal-in-space error ...
  relay-count:
    base: chelmins-2009
    method: aiding
    aiding: {case: chelmins-2009, architecture: imu+constellation}
    tracks: [circle-chelmins]
    grid:
      aiding.relay.satellites: [2, 4, 8, 12]
      aiding.links.relay.bias_m: [3.86, 10]
  # ... and IMU + beacon against the mast height and the update interval.
  beacon-mast:
    base: chelmins-2009
    method: aiding
    aiding: {case: chelmins-2009, architecture: imu+beacon}
    tracks: [straight-chelmins]
    grid:
      aiding.beacon.mast_m: [2, 5, 10, 20]
      aiding.links.beacon.interval_s: [1, 10]

  # ... and IMU + relays at the south pole (12 satellites of navi613-12, the real sky, 6 h)
  # against the pseudorange noise and the update interval (the measurement-noise sweep).
  relay-noise:
    base: south-pole-earth-up
    method: aiding
    aiding: {case: south-pole-earth-up, architecture: imu+constellation}
    tracks: [circle-south-pole]
    grid:
      aiding.links.relay.range_m: [0.3, 1, 3, 10]
      aiding.links.relay.interval_s: [1, 10, 60]

  # LinCov: the paper's IMU and tracks centred at latitudes -90..90 deg (0 E); at +-90 deg
  # the circle goes round the pole and the straight track crosses it (grid error frame).
  # The 6-h error moves by < 0.5 %; north and south differ because the clockwise circle
  # turns against the Moon's rotation at the north pole and with it at the south pole.
  latitude:
    base: paper
    method: lincov
    grid:
      center_lat_deg: [-90, -75, -45, 0, 45, 75, 90]

# The aided filter's Monte Carlo (100 histories replayed from each site's cube, imu+all on
# the circle) at the other sites too; the default run does it at the paper's site only.
# Measured: south pole, Earth up: NEES in its 95 % band for 95.8 % of the epochs, 99.6 % of
# the errors within +-3 sigma.
aiding:
  # RTS-smoothed sigma of every IMU architecture beside the filtered one (files and
  # figures; lunarnav.aiding.filter.smoother): about twice the covariance analysis' cost
  smoother: true
  cases:
    south-pole-earth-down:
      scenario: south-pole-earth-down
      geometry: sky
      montecarlo: {histories: 100, architectures: [imu+all], tracks: [circle-south-pole]}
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
    far-side:
      scenario: far-side
      geometry: sky
      montecarlo: {histories: 100, architectures: [imu+all], tracks: [circle-far-side]}
    # Mission viper-like (config/config.yaml): its Monte Carlo of 100 histories (replays the
    # scenario's cube, 100 histories here).
    viper-like:
      montecarlo: {histories: 100, architectures: [imu+odometry+nhc+zupt+zaru+sun], tracks: [viper-like]}
    # The opt-in mission presets (tracks and scenarios above): covariance analyses of each
    # rover's plausible sensor sets (what each carries is not all published: U), honest starts
    # (a Sun fix at the start, lunarnav.study.rover_start), the scorecard per case.
    # Pragyan: NavCam stereo pair (V, ISRO), wheels; a Sun sensor U.
    pragyan-like:
      scenario: pragyan-like
      geometry: sky
      architectures: [imu, imu+odometry+nhc+zupt+zaru, imu+odometry+nhc+zupt+zaru+sun, imu+vo+nhc+zupt+zaru, imu+vo+nhc+zupt+zaru+sun]
      # Wheel slip on flat mare regolith: "mild slip and skid" (Yutu-2's two years, Ding et al.,
      # Sci. Robot. 7, eabj6660 (2022), V, no number): bursts of 10 % (U), 60 s (U), one an hour (U)
      rover: {odometer_slip_bursts_per_h: 1, odometer_slip_burst_s: 60, odometer_slip_fraction: 0.1, odometer_slip_in_filter: true}
    # Yutu-2: IMU + vision (the Yutu class, Liu et al. 2015, V), wheels; a Sun sensor U.
    yutu2-like:
      scenario: yutu2-like
      geometry: sky
      architectures: [imu, imu+odometry+nhc+zupt+zaru, imu+odometry+nhc+zupt+zaru+sun, imu+vo+nhc+zupt+zaru, imu+vo+nhc+zupt+zaru+sun]
      # Yutu-2's own "mild slip and skid" (Ding et al. 2022, V, no number): as pragyan-like (U)
      rover: {odometer_slip_bursts_per_h: 1, odometer_slip_burst_s: 60, odometer_slip_fraction: 0.1, odometer_slip_in_filter: true}
    # LTV: odometry on four wheels and a Sun heading as the Apollo LRV (V: MSFC 1972); star
    # tracker and VO U.
    ltv-sortie:
      scenario: ltv-sortie
      geometry: sky
      architectures: [imu, imu+odometry+nhc, imu+odometry+nhc+zupt+zaru, imu+odometry+nhc+zupt+zaru+sun, imu+odometry+nhc+zupt+zaru+star, imu+vo+nhc+zupt+zaru+star]
      # Wheel slip at 15 km/h on polar highland slopes: 21 % bursts (V as a magnitude, Li et al.,
      # as viper-like), 30 s each (125 m, U), two an hour (U)
      rover: {odometer_slip_bursts_per_h: 2, odometer_slip_burst_s: 30, odometer_slip_fraction: 0.21, odometer_slip_in_filter: true}
    # The multi-day traverse (track above): viper-like's odometer set and its best set, the
    # covariance analysis over 54 h at 1 Hz (194,400 steps), an honest start (a star or Sun fix
    # at rest, lunarnav.study.rover_start), ZUPT and ZARU at every stop and while parked, and
    # the zero-displacement update (+zdu) at every stop and park: a parked rover knows it has
    # not moved (one relative-position row per rest against the pose at its start, 1 cm per
    # axis, U: rover.zdu_sigma_m; lunarnav.aiding.models.rover, docs/aiding.md).
    viper-multiday:
      scenario: viper-multiday
      geometry: sky
      architectures: [imu+odometry+nhc+zupt+zaru+zdu+sun, imu+odometry+nhc+zupt+zaru+zdu+star, imu+vo+nhc+zupt+zaru+zdu+star]
      # viper-like's wheel slip (config/config.yaml: 21 % bursts of 60 s, one an hour)
      rover: {odometer_slip_bursts_per_h: 1, odometer_slip_burst_s: 60, odometer_slip_fraction: 0.21, odometer_slip_in_filter: true}
    # The multi-day traverse's Monte Carlo (issue 29): viper-like's Monte Carlo set with the
    # zero-displacement update, 20 histories through the three shifts and two nights, the
    # extended filter (NEES against its chi-square band for 20 histories: docs/aiding.md).
    viper-multiday-mc:
      scenario: viper-multiday-mc
      geometry: sky
      architectures: [imu+odometry+nhc+zupt+zaru+zdu+sun]
      rover: {odometer_slip_bursts_per_h: 1, odometer_slip_burst_s: 60, odometer_slip_fraction: 0.21, odometer_slip_in_filter: true}
      montecarlo: {histories: 20, architectures: [imu+odometry+nhc+zupt+zaru+zdu+sun], tracks: [viper-multiday]}
    # Their start is the anchors' (lunarnav.study.rover_anchors: the IMU's initial attitude),
    # so both say initial: known (a STIM300 cannot gyrocompass at 44 N: 76 deg).
    lrv-apollo16:
      scenario: lrv-apollo16
      initial: known
      architectures: [imu+odometry, imu+odometry+nhc, imu+odometry+nhc+sun]
    yutu:
      scenario: yutu
      initial: known
      architectures: [imu, imu+vo, imu+vo+nhc]
    # The rover sensors in the closed-loop Monte Carlo (6 h, 100 histories). Measured on a
    # loaded machine (to be re-measured idle): paper circle imu+odometry+nhc NEES in its 95 %
    # band for 76 % of the epochs (median 1.73: the filter a little pessimistic), 99.9 % of the
    # errors within +-3 sigma, 3 x MC RMS 61.7/121/59 m at 1/3/6 h against the 3-sigma
    # 59.8/123/63.4 m, 100 s; imu+vo+sun 99.7 % in band, 60 s; south pole
    # imu+odometry+nhc+sun 77 % in band, 99.9 % within +-3 sigma, 117 s.
    # DEM heights on the draped traverse (issue 27 item 5; lunarnav.aiding.models.rover, sensor
    # dem; docs/physics.md, measurement models): its first hour with the vertical channel free,
    # the wheels and the NHC with and without a DEM height every 60 s (rover.dem_sigma_m 10 m
    # plus the 40-m cell's part), from a landing-site prior of 30 m (as south-pole-earth-down's)
    # and a known attitude (gyrocompassing is refused this near the pole). Measured (2026-12-24):
    # after 1 h sigma east/north/up 30.2/28.0/29.8 m without the DEM, 28.6/16.6/2.2 m with it
    # (the vertical held; the horizontal only where the gradient turns along the drive); its
    # Monte Carlo (extended filter, 100 histories, 37 s) NEES in its 95 % band at every epoch
    # (mean 2.14), 98 % of the errors within +-3 sigma.
    traverse-dem:
      scenario: traverse-connecting-ridge
      initial: known
      initial_position_sigma_m: 30
      architectures: [imu+odometry+nhc, imu+odometry+nhc+dem]
      montecarlo: {histories: 100, architectures: [imu+odometry+nhc+dem], tracks: [traverse-connecting-ridge]}
    # The full grid of the rover's own sensors at the paper's site (covariance analysis): the
    # IMU alone and with every combination of odometry, the non-holonomic constraint, Sun
    # heading, star tracker and visual odometry (32 architectures; ZUPT and ZARU need a
    # track with stops, `stops:` on a track). The default run's rover-paper case is its
    # six-architecture excerpt.
    rover-grid:
      scenario: paper
      geometry: sky
      architectures:
        - imu
        - imu+odometry
        - imu+nhc
        - imu+sun
        - imu+star
        - imu+vo
        - imu+odometry+nhc
        - imu+odometry+sun
        - imu+odometry+star
        - imu+odometry+vo
        - imu+nhc+sun
        - imu+nhc+star
        - imu+nhc+vo
        - imu+sun+star
        - imu+sun+vo
        - imu+star+vo
        - imu+odometry+nhc+sun
        - imu+odometry+nhc+star
        - imu+odometry+nhc+vo
        - imu+odometry+sun+star
        - imu+odometry+sun+vo
        - imu+odometry+star+vo
        - imu+nhc+sun+star
        - imu+nhc+sun+vo
        - imu+nhc+star+vo
        - imu+sun+star+vo
        - imu+odometry+nhc+sun+star
        - imu+odometry+nhc+sun+vo
        - imu+odometry+nhc+star+vo
        - imu+odometry+sun+star+vo
        - imu+nhc+sun+star+vo
        - imu+odometry+nhc+sun+star+vo
    rover-paper:
      montecarlo: {histories: 100, architectures: [imu+odometry+nhc, imu+vo+sun], tracks: [circle]}
    rover-south-pole:
      montecarlo: {histories: 100, architectures: [imu+odometry+nhc+sun], tracks: [circle-south-pole]}
    south-pole-earth-up:
      montecarlo: {histories: 100, architectures: [imu+all], tracks: [circle-south-pole]}
    # Chelmins et al. 2009: 100 histories of the chelmins-2009 cube (1 h). Measured: NEES in
    # its 95 % band for 96.7 % of the epochs, 99.1 % of the errors within +-3 sigma; 8-20 s
    # wall on 2 threads (idle or shared machine).
    chelmins-2009:
      montecarlo: {histories: 100, architectures: [imu+all], tracks: [circle-chelmins]}
    # Measurement faults and the innovation gate (issue 30; lunarnav.aiding.models.faults,
    # lunarnav.aiding.filter.gate): the chelmins-2009 set-up with a chi-square gate at 1 % false
    # alarms per row, three faults in the Monte Carlo's truth (the filter not told) -- relay1's
    # ephemeris broadcast 50 m wrong from 10 min on, multipath spikes of 20 sigma on 1 % of the
    # beacon's ranges, relay2's clock drifting 5 cm/s from 20 min on, the body-x accelerometer's
    # bias jumping 0.1 mg from 30 min on (in the truth's IMU increments) -- and the REPORT's
    # fault-tolerance table (each fault alone, with and without the gate). Measured 2026-12-24
    # (the case's five jobs 5 min 19 s on 2 shared cores, the table's eight runs 160 s): the
    # bias jump gated 915 m, ungated 305 m horizontal RMS, 11.3 % of all rows rejected, the NEES
    # never back in its band (a state fault the row gate cannot isolate, docs/aiding.md).
    chelmins-2009-faults:
      scenario: chelmins-2009
      initial_position_sigma_m: 100
      earth: {sub_earth_lat_deg: 6.8}
      relay: {satellites: 2, phase_deg: 180}
      beacon: {north_km: 1}
      links:
        relay: {bias_m: 0, bias_model: constant, interval_s: 1}
        beacon: {min_range_m: 0}
      architectures: [imu, imu+constellation, imu+all]
      # range_update: the modified truncated second-order filter's range rows (Gelb 1974, Applied
      # Optimal Estimation, sec. 6.1), the textbook filter for the 1-km beacon under the 100-m
      # prior: its linearised row misses |e_perp|^2 / 2 rho, which the gate took for faults
      # (docs/aiding.md, the innovation gate) -- a filter design choice, not a tuning.
      montecarlo:
        histories: 100
        architectures: [imu+all]
        tracks: [circle-chelmins]
        range_update: second-order
      gate: {p_false: 0.01, recover_after: 10}
      faults:
        - {kind: step, target: relay1, start_s: 600, size: 50}
        - {kind: outlier, target: beacon, rate: 0.01, size: 20}
        - {kind: ramp, target: relay2, start_s: 1200, size: 0.05}
        - {kind: bias_jump, target: accel_x, start_s: 1800, size: 0.1}

# navi.613's grid statistics over a sidereal month (655.7 h: every relative geometry of the
# 12-h orbits and the Moon's rotation) instead of the default run's 72 h
# (results/aiding/published.csv/.md; three jobs of about 1 min each on a shared machine).
published:
  navi613: {span_h: 655.7}
