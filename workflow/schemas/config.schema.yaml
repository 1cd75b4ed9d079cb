$schema: "https://json-schema.org/draft/2020-12/schema"
title: lunarnav study configuration
# The one home of every default and every allowed range of the configuration:
# lunarnav.study.config reads the defaults from here (config/README.md is generated from this
# file by lunarnav.study.config.catalogue_markdown; tests/test_config_catalogue.py fails when
# they drift). Every "description" is phrased to follow "must be": the workflow reports
# the first violation as one line, "config.<key>: must be <description>, got <value>"
# (lunarnav.study.config.check_config). The text after " -- " in a description is the reason
# for the range. Units: a key's suffix names its unit (lunarnav.core.units, the one registry:
# _deg, _h, _s, _hz, _m, _ppm, _mg, ...); "x-unit" gives it only for keys without one.
# Semantic checks (preset names, track names, the time grid, resources) are done by
# lunarnav.study.scenario, lunarnav.study.sweeps, lunarnav.study.sky_config and lunarnav.study.resources with
# the same one-line style.
description: >-
  a mapping with keys seed, maxima_histories, epoch, limits, implausible_speed_m_per_s, tracks,
  scenarios (and sweeps, sweep_jobs, track_jobs, sky, aiding, published)
type: object
additionalProperties: false
required: [scenarios]
properties:
  seed:
    description: >-
      an integer in [0, 18446744073709551615] (the master seed) -- numpy's SeedSequence
      takes any integer >= 0, but the seed is stored in every NetCDF file as an unsigned
      64-bit attribute, so it must be < 2^64
    type: integer
    minimum: 0
    maximum: 18446744073709551615
    default: 214354
    x-unit: "1"
  maxima_histories:
    description: >-
      an integer in [0, 100000] (histories per scenario and track for the distribution of
      the study maximum; 0 skips it) -- 1e5 histories pin the 95th percentile of the
      maximum to a fraction of a per cent; more only costs time
    type: integer
    minimum: 0
    maximum: 100000
    default: 1000
    x-unit: "1"
  epoch:
    description: an ISO 8601 UTC time such as 2006-05-01T00:00:00Z
    type: string
    pattern: "^[0-9]{4}-[0-9]{2}-[0-9]{2}[T ][0-9]{2}:[0-9]{2}(:[0-9]{2}(\\.[0-9]+)?)?(Z|[+]00:00)?$"
    default: "2006-05-01T00:00:00Z"
    x-unit: UTC
  limits:
    description: a mapping with keys disk_gb, memory_gb_per_job, jobs, enforce
    type: object
    default: {}
    additionalProperties: false
    properties:
      disk_gb:
        description: >-
          a number of GB in (0, 100000] (the disk all results/ files of the study may
          take, estimated before any job) -- the default leaves room on a machine with
          tens of GB free
        type: number
        exclusiveMinimum: 0
        maximum: 100000
        default: 50
        x-unit: GB (1e9 bytes)
      memory_gb_per_job:
        description: >-
          a number of GB in (0, 10000] (the peak memory one job may take, estimated) --
          the default lets two jobs (--cores 2) share a 24 GiB machine with room to spare
        type: number
        exclusiveMinimum: 0
        maximum: 10000
        default: 8
        x-unit: GB (1e9 bytes)
      jobs:
        description: >-
          an integer in [1, 10000000] (the jobs the study may have) -- Snakemake builds a
          DAG of 20,000 jobs in tens of seconds; beyond that the dry run alone takes minutes
        type: integer
        minimum: 1
        maximum: 10000000
        default: 20000
        x-unit: "1"
      enforce:
        description: >-
          true or false (false: print the estimate but run whatever it says; the explicit
          override for a bigger machine or a cluster)
        type: boolean
        default: true
  implausible_speed_m_per_s:
    description: >-
      a number of m/s in (0, 1000] (a track whose top speed exceeds it is flagged at the
      start of the run, in its tracks job's log and in the scenario's REPORT.md; nothing is
      refused) -- the fastest any rover has driven on the Moon is 18 km/h = 5.0 m/s (Apollo
      17 LRV, Cernan and Schmitt, 13 December 1972, from the mission transcripts; verified:
      Guinness World Records, "Lunar speed record"); the LRV was designed to cruise at
      about 8 km/h; the paper's tracks peak at 4.375 m/s
    type: number
    exclusiveMinimum: 0
    maximum: 1000
    default: 5.0
  sweep_jobs:
    description: >-
      one of point, sweep (point: one workflow job per grid point of a sweep; sweep: one
      job for all the points of a sweep, one after the other) -- the point files are the same
      either way; every job pays a start-up of about 2 s (Snakemake's spawn, the interpreter,
      the library's imports) beside a LinCov point's 2-4 s, so on a workstation one job per
      sweep saves most of that, while on a cluster one job per point runs the points on
      separate nodes, and adding a grid value runs only the new points' jobs
    enum: [point, sweep]
    default: point
  track_jobs:
    description: >-
      one of track, scenario (track: one workflow job per track for each of the rules
      tracks, noise, lincov, cube, figures and sky; scenario: one job per scenario for each, its
      tracks one after the other) -- the files are the same either way; such a job spends
      most of its 2-3 s CPU on its start-up (Snakemake's spawn, the interpreter, the
      library's imports), so on a workstation one job per scenario saves half of those
      start-ups, while on a cluster one job per track runs the tracks on separate nodes, and
      a change to one track reruns only that track's jobs
    enum: [track, scenario]
    default: track
  tracks:
    description: a mapping of track names to track parameters
    type: object
    default: {}
    propertyNames: {$ref: "#/$defs/name"}
    additionalProperties:
      $ref: "#/$defs/track"
  scenarios:
    description: a non-empty mapping of scenario names to scenarios
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/name"}
    additionalProperties:
      $ref: "#/$defs/scenario"
  # ---- radiometric aiding (lunarnav.study.aiding_config checks the cross-key rules: the IMU
  # step, the periapsis, the case's tracks and architectures) ----
  aiding:
    description: a mapping of aiding defaults (the keys of a case) and cases
    type: object
    additionalProperties: false
    properties:
      cases:
        description: a mapping of aiding case names to cases (each names its IMU scenario)
        type: object
        default: {}
        propertyNames: {$ref: "#/$defs/name"}
        additionalProperties:
          anyOf:
            - type: "null"
            - $ref: "#/$defs/aiding_case"
      geometry: {$ref: "#/$defs/aiding_keys/geometry"}
      architectures: {$ref: "#/$defs/aiding_keys/architectures"}
      output_interval_s: {$ref: "#/$defs/aiding_keys/output_interval_s"}
      initial: {$ref: "#/$defs/aiding_keys/initial"}
      alignment_s: {$ref: "#/$defs/aiding_keys/alignment_s"}
      initial_position_sigma_m: {$ref: "#/$defs/aiding_keys/initial_position_sigma_m"}
      initial_velocity_sigma_m_s: {$ref: "#/$defs/aiding_keys/initial_velocity_sigma_m_s"}
      initial_attitude_sigma_deg: {$ref: "#/$defs/aiding_keys/initial_attitude_sigma_deg"}
      initial_heading_sigma_deg: {$ref: "#/$defs/aiding_keys/initial_heading_sigma_deg"}
      converge_threshold_m: {$ref: "#/$defs/aiding_keys/converge_threshold_m"}
      links: {$ref: "#/$defs/aiding_keys/links"}
      clock: {$ref: "#/$defs/aiding_keys/clock"}
      relay: {$ref: "#/$defs/aiding_keys/relay"}
      beacon: {$ref: "#/$defs/aiding_keys/beacon"}
      earth: {$ref: "#/$defs/aiding_keys/earth"}
      montecarlo: {$ref: "#/$defs/aiding_keys/montecarlo"}
      smoother: {$ref: "#/$defs/aiding_keys/smoother"}
      gate: {$ref: "#/$defs/aiding_keys/gate"}
      faults: {$ref: "#/$defs/aiding_keys/faults"}
      rover: {$ref: "#/$defs/aiding_keys/rover"}
  sweeps:
    # parameter sweeps (lunarnav.study.sweeps): the grid's parameter names and values are
    # checked there, with the same one-line messages
    description: a mapping of sweep names to sweep definitions
    type: object
    default: {}
    propertyNames: {$ref: "#/$defs/name"}
    additionalProperties:
      $ref: "#/$defs/sweep"
  # ---- sky geometry (lunarnav.study.sky_config checks the details) ----
  published:
    description: >-
      a mapping with keys navi613, terrain (the set-up choices of the published-results cases,
      lunarnav.aiding.trades.published; what the publications state is fixed there)
    type: object
    additionalProperties: false
    properties:
      navi613:
        description: >-
          a mapping with keys epoch, span_h, steps_s, convergence_rel, cond_max,
          cond_max_sensitivity, lat_min_deg, lat_step_deg, lon_step_deg, propagator, phase_offsets_deg,
          melman_after_s (our choices where the publications state none)
        type: object
        additionalProperties: false
        properties:
          epoch:
            $ref: "#/$defs/iso_utc"
            description: >-
              an ISO 8601 UTC time such as 2026-01-28T10:00:00Z (t = 0 of the navi.613 grid
              statistics; their table 1 elements hold at it) -- inside the DE421 span
            default: "2026-01-28T10:00:00Z"
          span_h:
            description: >-
              a number of hours in [1, 2000] (time over which the grid statistics are
              taken) -- 72 h in the default run; a sidereal month (655.7 h, every relative
              geometry of the 12-h orbits and the Moon's rotation) in config/extras.yaml;
              2000 h is three months
            type: number
            minimum: 1
            maximum: 2000
            default: 72.0
          steps_s:
            description: >-
              a list of numbers of seconds in [10, 86400], each a multiple of the smallest
              (the step-convergence ladder of the grid statistics: each is computed at every
              step, on epochs 0, s, 2 s, ...; the coarsest step from which every finer one
              changes the compared statistics by less than convergence_rel is used) -- 600 s
              alone lands on the symmetric instants of the in-phase constellations (the
              most singular instants of navi613-8 and -12 fall on multiples of 600 s)
            type: array
            minItems: 1
            items:
              type: number
              minimum: 10
              maximum: 86400
            default: [600.0, 300.0, 120.0, 60.0, 30.0]
          convergence_rel:
            description: >-
              a number in [0.0001, 0.5] (relative change of the availability and the
              horizontal / vertical statistics between a step and the next finer one below
              which the step counts as converged)
            type: number
            minimum: 0.0001
            maximum: 0.5
            default: 0.01
          cond_max:
            description: >-
              a number in [10, 1e12] (condition number of the 3-D + clock geometry matrix
              above which an epoch is flagged near-singular, counted, and gives no fix) --
              1000: on these geometries PDOP is about a third of the condition number, so
              PDOP about 330 and UERE x PDOP about 1.3 km, no navigation fix; the
              16-satellite set never exceeds 35. Near a singular instant the DOP grows as
              1 / |t - t0|, so its time mean over a grid that may land arbitrarily close
              has no limit without such a cut
            type: number
            minimum: 10
            maximum: 1.0e+12
            default: 1000.0
          cond_max_sensitivity:
            description: >-
              a list of numbers in [10, 1e12] (other cuts at which the statistics of the
              constellations with flagged epochs are also shown, at the chosen step: how
              much of the in-phase sets' figures the cut decides)
            type: array
            minItems: 1
            items:
              type: number
              minimum: 10
              maximum: 1.0e+12
            default: [100.0, 10000.0, 1000000.0]
          lat_min_deg:
            description: >-
              a latitude in degrees in [-89, -1] (the grid's outer ring) -- navi.613's
              south-polar grid is not stated in what we read; 80 S is our choice
            type: number
            minimum: -89
            maximum: -1
            default: -80.0
          lat_step_deg:
            description: a number of degrees in [0.1, 45] (between rings of the grid)
            type: number
            minimum: 0.1
            maximum: 45
            default: 2.0
          lon_step_deg:
            description: a number of degrees in [1, 180] (between points on a ring)
            type: number
            minimum: 1
            maximum: 180
            default: 30.0
          propagator:
            description: >-
              one of two-body, j2, j2+earth (of the satellites over the span; navi.613's
              STK propagator is not stated)
            enum: [two-body, j2, j2+earth]
            default: j2+earth
          phase_offsets_deg:
            description: >-
              a list of angles in degrees in (0, 180] (inter-plane phase offsets of the
              labelled case-B sensitivity: plane k of navi613-12 shifted by k times each;
              beside the printed in-phase set, never in its place) -- 30 deg is the
              Walker 12/4/1 pattern
            type: array
            minItems: 1
            items:
              type: number
              exclusiveMinimum: 0
              maximum: 180
            default: [7.5, 15.0, 30.0]
          melman_after_s:
            description: >-
              a number of seconds in [0, 21600] (start of the part of the aided run over
              which Melman et al. 2022's 3-sigma bound is compared: after the filter has
              converged from its landing-site prior) -- 300 s, the convergence time
              Chelmins et al. 2009 state for an aided lunar-surface filter from a 100-m
              prior
            type: number
            minimum: 0
            maximum: 21600
            default: 300.0
      terrain:
        description: >-
          a mapping with keys epoch, years, step_h (the span of the south-pole terrain
          anchors, lunarnav.study.terrain_anchors: Bryant 2009, Sharpe & Schrunk 2003,
          Glaser et al. 2014; their own spans are multi-year, 19 years)
        type: object
        additionalProperties: false
        properties:
          epoch:
            $ref: "#/$defs/iso_utc"
            description: >-
              an ISO 8601 UTC time such as 2026-01-01T00:00:00Z (start of the shares) --
              inside the DE421 span
            default: "2026-01-01T00:00:00Z"
          years:
            description: >-
              a number of years in [0.01, 19] (365.25 days each) over which the shares are
              counted -- one year in the default run; 18.6 years is the full nodal cycle
            type: number
            minimum: 0.01
            maximum: 19
            default: 1.0
          step_h:
            description: a number of hours in [0.1, 24] (between samples of the shares)
            type: number
            minimum: 0.1
            maximum: 24
            default: 1.0
  sky:
    description: a mapping with keys month_start, month_sites, sources, constellations
    type: object
    additionalProperties: false
    properties:
      month_start:
        $ref: "#/$defs/iso_utc"
        description: >-
          an ISO 8601 UTC time such as 2026-01-28T10:00:00Z (start of the one-month
          Earth-elevation figure) -- inside the DE421 span (1900-2050)
        default: "2026-01-01T00:00:00Z"
      month_sites:
        description: >-
          a list of site names (south-pole, connecting-ridge, far-side) -- the sites of
          lunarnav.core.tracks.SITES: Earth always up, Earth on the horizon, Earth never up
        type: array
        items:
          enum: [south-pole, connecting-ridge, far-side]
        default: [south-pole, connecting-ridge, far-side]
      sources:
        description: >-
          a mapping of source names to sources (kind earth, sun, dsn, relay or beacon) --
          the default is the Earth, the Sun, the three DSN 70-m antennas, the navi613-12
          relay constellation and a beacon at the track start
        type: object
        minProperties: 1
        additionalProperties:
          $ref: "#/$defs/sky_source"
        default:
          earth: {kind: earth, mask_deg: 0.0}
          sun: {kind: sun, mask_deg: 0.0}
          dss14: {kind: dsn, station: DSS-14, mask_deg: 0.0, station_mask_deg: 10.0}
          dss43: {kind: dsn, station: DSS-43, mask_deg: 0.0, station_mask_deg: 10.0}
          dss63: {kind: dsn, station: DSS-63, mask_deg: 0.0, station_mask_deg: 10.0}
          relay:
            kind: relay
            constellation: navi613-12
            propagator: j2+earth
            mask_deg: 5.0
            occultation_margin_km: 0.0
          beacon: {kind: beacon, mast_m: 2.0, rover_antenna_m: 2.0}
      constellations:
        description: a mapping of constellation names to {frame, satellites}
        type: object
        additionalProperties:
          $ref: "#/$defs/sky_constellation"
        default: {}
      terrain:
        description: >-
          none (the smooth sphere: today's sky, bit for bit) or a mapping {dem, disc,
          antenna_height_m, mask_spacing_m} -- the Earth, the Sun, DSN stations, relays and
          beacons hidden by the DEM's horizon masks along the track are not visible, a
          source's mask_deg becoming a margin above the terrain's skyline
          (lunarnav.sky.terrain_masks)
        default: none
        anyOf:
          - {const: none}
          - $ref: "#/$defs/sky_terrain"

$defs:
  name:
    # The one pattern of every name that becomes a path (scenario, track, sweep):
    # lunarnav.study.config.check_names adds case-insensitive uniqueness and the names
    # reserved by results/ (lunarnav.study.config.RESERVED_NAMES).
    description: >-
      a name of 1 to 64 letters, digits, '-', '_' or '.' starting with a letter or digit --
      names become file and folder names under results/ (64 keeps every path component
      far below the 255-byte limit of the file system)
    type: string
    pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"
  # ---- sky geometry ----
  iso_utc:
    description: an ISO 8601 UTC time such as 2026-01-28T10:00:00Z
    type: string
    pattern: "^[0-9]{4}-[0-9]{2}-[0-9]{2}[T ][0-9]{2}:[0-9]{2}(:[0-9]{2}(\\.[0-9]+)?)?(Z|[+]00:00)?$"
  sky_terrain:
    description: a mapping with keys dem, disc, antenna_height_m, mask_spacing_m
    type: object
    additionalProperties: false
    properties:
      dem:
        description: >-
          south-pole (the shipped LOLA LDEM_4 and 200-m south-pole grid,
          lunarnav.terrain.bundled) or a list of DEM files (PDS3 .LBL labels, NetCDF .nc
          polar-stereographic grids with a CF grid_mapping, GeoTIFF .tif/.tiff
          polar-stereographic or equirectangular tiles, lunarnav.terrain.geotiff), finest wins
        default: south-pole
        anyOf:
          - {const: south-pole}
          - {type: array, minItems: 1, items: {type: string, minLength: 1}}
      sha256sums:
        description: a SHA256SUMS file checking the DEM files on load (optional)
        type: string
        minLength: 1
      disc:
        description: >-
          centre or limb -- the Earth and the Sun are hidden when their centre (centre) or
          their whole disc (limb) is below the terrain
        enum: [centre, limb]
        default: centre
      antenna_height_m:
        description: the rover antenna (observer) height above the terrain in metres, in [0, 1000]
        type: number
        minimum: 0
        maximum: 1000
        default: 2.0
      mask_spacing_m:
        description: >-
          the ground distance in metres between cached horizon masks along the track, in
          (0, 100000] (the issue's 50-100 m)
        type: number
        exclusiveMinimum: 0
        maximum: 100000
        default: 100.0
  sky_source:
    description: a mapping with kind (earth, sun, dsn, relay, beacon) and its options
    type: object
    additionalProperties: false
    properties:
      kind: {description: "one of earth, sun, dsn, relay, beacon", enum: [earth, sun, dsn, relay, beacon]}
      mask_deg:
        description: >-
          an elevation in degrees in [-90, 90] (the rover-side mask) -- 0 is the
          geometric horizon, 5 a terrain or multipath margin, -90 no mask
        type: number
        minimum: -90
        maximum: 90
        default: 0.0
      station:
        description: one of DSS-14, DSS-43, DSS-63 (the DSN 70-m antennas, ITRF2005)
        enum: [DSS-14, DSS-43, DSS-63]
      station_mask_deg:
        description: >-
          an elevation in degrees in [-90, 90] (the DSN station's own mask) -- 10 deg is
          the analysis mask; the antennas' mechanical limit is about 6 deg
        type: number
        minimum: -90
        maximum: 90
        default: 10.0
      constellation:
        description: a constellation name (navi613-8, navi613-12, navi613-16, ely-elfo-3 or one under sky.constellations)
        type: string
        default: navi613-12
      propagator:
        description: >-
          one of two-body, j2, j2+earth -- two-body is the closed form; the Earth's pull
          moves an ELFO satellite about 35 km in 6 h
        enum: [two-body, j2, j2+earth]
        default: two-body
      occultation_margin_km:
        description: >-
          a number of km in [0, 1000] (height above the surface a line of sight must
          clear) -- 1000 km is more than half a lunar radius
        type: number
        minimum: 0
        maximum: 1000
        default: 0.0
      epoch:
        description: >-
          an ISO 8601 UTC time such as 2026-01-28T10:00:00Z (relay: the epoch of the
          constellation's elements; a sky at another epoch starts from the elements carried
          there by the secular J2 and Earth rates) -- absent, the elements hold at every
          scenario's epoch
        $ref: "#/$defs/iso_utc"
      mast_m:
        description: >-
          a height in metres in [0, 1000] (the beacon mast) -- 1 km is beyond any mast
          a lander could carry
        type: number
        minimum: 0
        maximum: 1000
        default: 2.0
      rover_antenna_m:
        description: >-
          a height in metres in [0, 1000] (the rover's antenna) -- 1 km is beyond any
          rover
        type: number
        minimum: 0
        maximum: 1000
        default: 2.0
      lat_deg:
        $ref: "#/$defs/track_parameters/center_lat_deg"
        description: >-
          a latitude in degrees in [-90, 90] (the beacon; with lon_deg, else the track
          start) -- a latitude
      lon_deg:
        $ref: "#/$defs/track_parameters/center_lon_deg"
        description: >-
          a longitude in degrees in [-360, 360] (the beacon; with lat_deg, else the track
          start) -- one turn either way
  sky_constellation:
    description: a mapping with frame (op or me) and a non-empty list of satellites
    type: object
    additionalProperties: false
    required: [satellites]
    properties:
      frame:
        description: >-
          one of op, me (elements in the Earth-Moon orbit plane or the lunar mean equator)
          -- the frozen-orbit literature (navi.613) gives them in the orbit plane
        enum: [op, me]
        default: op
      satellites:
        description: a non-empty list of element mappings (a_km, e, i_deg, raan_deg, argp_deg, mean_anomaly_deg)
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [a_km, e]
          properties:
            a_km:
              description: >-
                a semi-major axis in km in (0, 1000000] (the periapsis must also clear
                the Moon) -- beyond 1e6 km the Earth, not the Moon, holds the orbit
              type: number
              exclusiveMinimum: 0
              maximum: 1000000
            e:
              description: an eccentricity in [0, 1) -- 1 and above is not an orbit
              type: number
              minimum: 0
              exclusiveMaximum: 1
              x-unit: "1"
            i_deg: {$ref: "#/$defs/sky_angle"}
            raan_deg: {$ref: "#/$defs/sky_angle"}
            argp_deg: {$ref: "#/$defs/sky_angle"}
            mean_anomaly_deg: {$ref: "#/$defs/sky_angle"}
  sky_angle:
    description: an angle in degrees in [-360, 360] -- one turn either way
    type: number
    minimum: -360
    maximum: 360
    default: 0.0
  # ---- end sky geometry ----

  # ---- radiometric aiding: the keys of an aiding case (and of the aiding: defaults) ----
  # Defaults: the published budgets cited in lunarnav.aiding.models.measurements (the numeric
  # core's own DEFAULT_LINKS / DEFAULT_CLOCK; tests/test_aiding_config_schema.py keeps the
  # two equal) and config/config.yaml.
  aiding_link:
    description: >-
      a mapping with keys range_m, range_rate_mm_s, bias_m, interval_s, elevation_mask_deg,
      min_range_m, bias_model, bias_tau_s, bias_growth_m_sqrt_h, upload_interval_h, sat_clock_m,
      sat_clock_model, sat_clock_tau_s, sat_clock_growth_m_sqrt_h
    type: object
    additionalProperties: false
    properties:
      range_m:
        description: >-
          a number in [0, 1e9] (1-sigma white range noise in m) -- a noise sigma cannot
          be negative; 0 is a perfect measurement; at most 1e9 m: farther than the Earth (4.06e8 m
          at lunar apogee), longer than any range of the study
        type: number
        minimum: 0
        maximum: 1.0e+9
      range_rate_mm_s:
        description: >-
          a number in [0, 2.99792458e11] (1-sigma white range-rate noise in mm/s; 0 drops the
          range rate) -- a noise sigma cannot be negative; at most c: no range rate is faster
          than light
        type: number
        minimum: 0
        maximum: 2.99792458e+11
        x-unit: mm/s
      bias_m:
        description: >-
          a number in [0, 1e9] (1-sigma source-side range error in m per source: station
          bias, signal-in-space error, survey error; for message-age its 1-sigma just after
          an upload) -- a sigma cannot be negative; at most 1e9 m: farther than the Earth (4.06e8 m
          at lunar apogee), longer than any range of the study
        type: number
        minimum: 0
        maximum: 1.0e+9
      bias_model:
        description: >-
          one of constant, gauss-markov, message-age, pass (how the source-side error
          varies: a random constant, a first-order Gauss-Markov process of bias_tau_s, a
          random walk of bias_growth_m_sqrt_h restarted at each navigation-message upload,
          or a constant redrawn at the start of each pass)
        enum: [constant, gauss-markov, message-age, pass]
      bias_tau_s:
        description: >-
          a number in (0, 10000000] (correlation time in s of the gauss-markov error) -- a time
          constant is positive; at most ~4 months, as the IMU's (longer is a random constant:
          use bias_model constant)
        type: number
        exclusiveMinimum: 0
        maximum: 10000000
      bias_growth_m_sqrt_h:
        description: >-
          a number in [0, 3.7e7] (message-age growth in m per sqrt(hour): sigma(age)^2 =
          bias_m^2 + growth^2 age) -- a random-walk intensity cannot be negative; at most 3.7e7
          m/sqrt(h): 1e9 m (farther than the Earth) after the longest run, 720 h
        type: number
        minimum: 0
        maximum: 3.7e+7
        x-unit: m/sqrt(h)
      upload_interval_h:
        description: >-
          a number in (0, 720] (hours between navigation-message uploads of one satellite;
          the satellites of a constellation are uploaded in turn) -- an interval is positive; at
          most the longest run, duration_h's 720 h
        type: number
        exclusiveMinimum: 0
        maximum: 720
      sat_clock_m:
        description: >-
          a number in [0, 1e9] (1-sigma satellite clock / time-synchronisation error in m;
          0 when the signal-in-space figure already holds it) -- a sigma cannot be negative; at most
          1e9 m: farther than the Earth (4.06e8 m at lunar apogee), longer than any range of the
          study
        type: number
        minimum: 0
        maximum: 1.0e+9
      sat_clock_model:
        description: >-
          one of constant, gauss-markov, message-age, pass (as bias_model, for the satellite
          clock; reset at the same uploads)
        enum: [constant, gauss-markov, message-age, pass]
      sat_clock_tau_s:
        description: >-
          a number in (0, 10000000] (correlation time in s of a gauss-markov satellite clock
          error) -- a time constant is positive; at most ~4 months, as the IMU's (longer is a
          random constant: use sat_clock_model constant)
        type: number
        exclusiveMinimum: 0
        maximum: 10000000
      sat_clock_growth_m_sqrt_h:
        description: >-
          a number in [0, 3.7e7] (message-age growth of the satellite clock error in m per
          sqrt(hour)) -- a random-walk intensity cannot be negative; at most 3.7e7 m/sqrt(h): 1e9 m
          (farther than the Earth) after the longest run, 720 h
        type: number
        minimum: 0
        maximum: 3.7e+7
        x-unit: m/sqrt(h)
      interval_s:
        description: >-
          a number in (0, 2592000] (seconds between measurements; a multiple of the IMU step)
          -- the filter updates on the IMU grid; at most the longest run, duration_h's 720 h
          (2,592,000 s)
        type: number
        exclusiveMinimum: 0
        maximum: 2592000
      elevation_mask_deg:
        description: >-
          a number in [-90, 90] (rover-side elevation mask in degrees; -90 no mask) --
          an elevation
        type: number
        minimum: -90
        maximum: 90
      min_range_m:
        description: >-
          a number in [0, 1e9] (no measurement closer than this, in m) -- near a mast the
          range is too nonlinear for the linearised filter; at most 1e9 m: farther than the Earth
          (4.06e8 m at lunar apogee), longer than any range of the study
        type: number
        minimum: 0
        maximum: 1.0e+9
  aiding_keys:
    geometry:
      description: >-
        one of synthetic, sky (source geometry: lunarnav.aiding.models.sources from the earth, relay and
        beacon keys, or the ephemeris sources of the sky: block)
      enum: [synthetic, sky]
      default: synthetic
    architectures:
      description: a list of architecture names (lunarnav.aiding.trades.trades.ARCHITECTURES)
      type: array
      items: {type: string}
      default:
        [imu, radio-earth, radio-constellation, radio-beacon, imu+earth, imu+constellation, imu+beacon, imu+all]
    rover:
      description: >-
        a mapping of the rover sensors' noise (architectures name the sensors: imu+odometry,
        imu+odometry+nhc+zupt, imu+vo+sun+constellation, ...; lunarnav.aiding.models.rover, which
        cites every default)
      type: object
      additionalProperties: false
      properties:
        odometer_sigma_m_s:
          description: >-
            a number in [0, 10] (odometer speed noise, m/s) -- 0.05 m/s wheel-speed sensor
            (NAVIGATION journal rover paper, V)
          type: number
          minimum: 0
          maximum: 10
          default: 0.05
          x-unit: m/s
        odometer_scale_factor_ppm:
          description: >-
            a number in [0, 500000] (1-sigma odometer scale factor, ppm) -- 1 % (U: a
            calibrated wheel on firm ground; MER wheel-only ~10 % with slip)
          type: number
          minimum: 0
          maximum: 500000
          default: 10000
        nhc_sigma_m_s:
          description: >-
            a number in (0, 10] (lateral and vertical body velocity noise, m/s) -- 0.05 as
            coded in WVU corenav (V)
          type: number
          exclusiveMinimum: 0
          maximum: 10
          default: 0.05
          x-unit: m/s
        zupt_sigma_m_s:
          description: a number in (0, 10] (zero-velocity noise, m/s) -- 0.02 in WVU corenav (V)
          type: number
          exclusiveMinimum: 0
          maximum: 10
          default: 0.02
          x-unit: m/s
        sun_sigma_deg:
          description: >-
            a number in (0, 90] (Sun-sensor heading noise at the horizon, deg; grows as
            1/cos(elevation)) -- 1.5 deg MER Pancam (V), 0.1 deg a dedicated Sun sensor
          type: number
          exclusiveMinimum: 0
          maximum: 90
          default: 1.5
        sun_interval_s:
          description: >-
            a number in (0, 2592000] (seconds between Sun headings; a multiple of the IMU step) --
            10 min, a Sun-sensor look per leg of driving (U); at most the longest run, duration_h's
            720 h (2,592,000 s)
          type: number
          exclusiveMinimum: 0
          maximum: 2592000
          default: 600
        sun_mask_deg:
          description: a number in [-90, 90] (the Sun's elevation below which no heading) -- an elevation
          type: number
          minimum: -90
          maximum: 90
          default: 0.0
        star_sigma_arcsec:
          description: >-
            a number in (0, 3600] (star-tracker attitude noise per axis, arcsec) -- 5
            arcsec, the arcsecond class (U)
          type: number
          exclusiveMinimum: 0
          maximum: 3600
          default: 5.0
        star_sun_exclusion_deg:
          description: >-
            a number in [0, 90] (no star fix with the Sun within this of the zenith
            boresight, deg) -- 30 deg (U)
          type: number
          minimum: 0
          maximum: 90
          default: 30.0
        vo_fraction:
          description: >-
            a number in [0, 1] (visual-odometry error per baseline as a fraction of the
            distance) -- 0.01, the 1-2 % class of MER and Yutu (U as a white error)
          type: number
          minimum: 0
          maximum: 1
          default: 0.01
          x-unit: "1"
        vo_dropout:
          description: >-
            a number in [0, 1) (share of the baselines without a VO solution) -- MER VO
            converged on 95-97 % of drives (V)
          type: number
          minimum: 0
          exclusiveMaximum: 1
          default: 0.0
          x-unit: "1"
        odometer_slip_bursts_per_h:
          description: >-
            a number in [0, 3600] (odometer slip bursts per hour of the Monte Carlo's truth,
            a Poisson process; 0: none) -- off by default (U: no published burst
            statistics used; lunarnav.aiding.models.rover)
          type: number
          minimum: 0
          maximum: 3600
          default: 0.0
        odometer_slip_burst_s:
          description: >-
            a number in (0, 86400] (duration of one slip burst, s) -- 30 s (U)
          type: number
          exclusiveMinimum: 0
          maximum: 86400
          default: 30.0
        odometer_slip_fraction:
          description: >-
            a number in [0, 10] (extra odometer speed during a burst as a fraction of the true
            speed: the wheels turn more than the ground goes by) -- 0.2 (U)
          type: number
          minimum: 0
          maximum: 10
          default: 0.2
          x-unit: "1"
        odometer_slip_in_filter:
          description: >-
            true or false (the filter's odometer variance gains the white noise of the bursts'
            power at zero frequency, (f v)^2 S_0 / dt; false: the filter does not know them, a
            mis-modelled case) -- false
          type: boolean
          default: false
        dem_sigma_m:
          description: >-
            a number in (0, 10000] (the DEM's vertical accuracy, m: the noise of a DEM height,
            architecture +dem, with the cell's part added from the slope) -- 10 m, the LOLA
            radial accuracy issue 27 quotes (U: Smith et al. 2010/2017 not read; the shipped
            grids' README states none)
          type: number
          exclusiveMinimum: 0
          maximum: 10000
          default: 10.0
          x-unit: m
        dem_interval_s:
          description: >-
            a number in (0, 2592000] (seconds between DEM heights; a multiple of the IMU step) --
            60 s, about half a 40-m cell at the traverse's 0.35 m/s (U: a DEM error is
            correlated over a cell); at most the longest run, duration_h's 720 h (2,592,000 s)
          type: number
          exclusiveMinimum: 0
          maximum: 2592000
          default: 60.0
          x-unit: s
        zdu_sigma_m:
          description: >-
            a number in (0, 10] (the zero-displacement update's noise per axis, m, architecture
            +zdu: one relative-position row set per rest against the pose at the rest's start)
            -- 0.01 m, wheels settling and the suspension flexing by mm-cm (U: no published
            value used); at most a 10-m rover's own size
          type: number
          exclusiveMinimum: 0
          maximum: 10
          default: 0.01
          x-unit: m
        zdu_min_rest_s:
          description: >-
            a number in [0, 2592000] (the shortest rest, stop or park, that gets a zero-displacement
            update, s; 0: every one) -- 0 (every rest: a rover that has not moved knows it); at
            most the longest run, duration_h's 720 h (2,592,000 s)
          type: number
          minimum: 0
          maximum: 2592000
          default: 0.0
          x-unit: s
        tilt_sigma_deg:
          description: >-
            a number in (0, 10] (the inclinometer's white error per tilt axis at rest, deg,
            architecture +tilt: roll and pitch against the local vertical) -- 0.01 deg (V:
            Murata SCA121T data sheet, 0.0025 deg resolution at 10 Hz; U as a white error, the
            offset and its temperature drift not modelled)
          type: number
          exclusiveMinimum: 0
          maximum: 10
          default: 0.01
    gate:
      description: >-
        a mapping with keys p_false and recover_after (the Monte Carlo filters' chi-square
        innovation gate on every scalar row and its lock-out recovery; lunarnav.aiding.filter.gate)
      type: object
      additionalProperties: false
      properties:
        p_false:
          description: >-
            a number in [0, 0.5] (the probability that the gate rejects a clean row: the
            threshold on nu^2 / (h P h^T + R) is chi2.ppf(1 - p_false, 1); 0: no gate, every
            row processed) -- off by default, today's products unchanged
          type: number
          minimum: 0
          maximum: 0.5
          default: 0.0
          x-unit: "1"
        recover_after:
          description: >-
            an integer in [0, 100000] (the gate's lock-out recovery: after this many consecutive
            rejections of a source's rows of one type, the source is re-admitted, with the
            extended filter's covariance inflated to the row's nu^2 / S along the row alone or,
            when no other source passes, as a whole, or, if it had been validated and the others
            pass, excluded for the rest of the run: fault detection and exclusion,
            lunarnav.aiding.filter.gate; 0: no recovery, the plain gate) -- 0 by default
          type: integer
          minimum: 0
          maximum: 100000
          default: 0
          x-unit: "1"
    faults:
      description: >-
        a list of measurement faults of the Monte Carlo's truth, the filter not told
        (lunarnav.aiding.models.faults); each a mapping with keys kind, target, start_s, end_s,
        rate, size -- none by default; with faults the aiding report gains the
        fault-tolerance table (each fault alone, with and without the gate)
      type: array
      items: {$ref: "#/$defs/aiding_fault"}
      default: []
    smoother:
      description: >-
        true or false (also the fixed-interval RTS-smoothed covariance of every IMU
        architecture: smoothed_position_sigma in the file, dotted in the figure) -- about
        twice the filter's cost, so off by default (lunarnav.aiding.filter.smoother)
      type: boolean
      default: false
    output_interval_s:
      description: >-
        a number in (0, 2592000] (seconds between stored covariances; a multiple of the IMU
        step) -- the filter runs on the IMU grid; at most the longest run, duration_h's 720 h
        (2,592,000 s)
      type: number
      exclusiveMinimum: 0
      maximum: 2592000
      default: 60.0
    initial:
      description: >-
        one of auto, known, honest (the start of every drive of the case: known -- the
        paper's exactly known start, the initial_* keys as set; honest -- a rover at rest
        before its drive (lunarnav.study.rover_start): velocity to the ZUPT sigma, level from
        the accelerometers (bias / g), heading from a star or Sun fix at the start or
        gyrocompassing (eps / (Omega cos lat), refused near the pole), position to
        initial_position_sigma_m (0: errors relative to the start-of-drive fix); an
        initial_* key the case sets replaces its part; auto -- honest for a case that flies
        a rover sensor, else known) -- auto
      type: string
      enum: [auto, known, honest]
      default: auto
    alignment_s:
      description: >-
        a number of seconds in (0, 2592000] (how long an honest start's rover stands still
        aligning before the drive: the gyrocompass heading sigma is sqrt(eps^2 + ARW^2 / T) /
        (Omega cos lat), lunarnav.core.alignment) -- 1 h (U: a choice; the bias limit
        eps / (Omega cos lat) is reached only over many hours)
      type: number
      exclusiveMinimum: 0
      maximum: 2592000
      default: 3600.0
      x-unit: s
    initial_position_sigma_m:
      description: >-
        a number in [0, 1737400] (1-sigma initial position error in m; 0: the paper's known
        start) -- a sigma cannot be negative; at most the Moon's radius (1,737.4 km): a wider prior
        puts the rover off the Moon
      type: number
      minimum: 0
      maximum: 1737400
      default: 0.0
    initial_velocity_sigma_m_s:
      description: >-
        a number in [0, 2400] (1-sigma initial velocity error in m/s, horizontal in surface
        mode; 0: the paper's known start) -- a sigma cannot be negative; at most 2,400 m/s, above
        the Moon's escape speed (2.38 km/s): faster, no rover stays on the Moon
      type: number
      minimum: 0
      maximum: 2400
      default: 0.0
    initial_attitude_sigma_deg:
      description: >-
        a number in [0, 90] (1-sigma initial level (roll/pitch) error in degrees beyond the
        IMU's initial attitude error; 0: none) -- a small-angle error model
      type: number
      minimum: 0
      maximum: 90
      default: 0.0
    initial_heading_sigma_deg:
      description: >-
        a number in [0, 90] (1-sigma initial heading error in degrees beyond the IMU's
        initial attitude error; 0: none) -- a small-angle error model
      type: number
      minimum: 0
      maximum: 90
      default: 0.0
    converge_threshold_m:
      description: >-
        a number in (0, 1.1e7] (horizontal 3-sigma in m that counts as converged) -- a zero
        threshold is never reached; at most 1.1e7 m, the Moon's circumference (1.09e7 m): a larger
        3-sigma is met by any position on it
      type: number
      exclusiveMinimum: 0
      maximum: 1.1e+7
      default: 10.0
    links:
      description: a mapping with keys dsn, relay, beacon (the radiometric links)
      type: object
      additionalProperties: false
      properties:
        dsn:
          $ref: "#/$defs/aiding_link"
          description: >-
            a mapping of the DSN link's keys -- two-way range 1 m, bias 2 m redrawn at each
            pass, range rate 0.1 mm/s at 60 s (DSN 810-005), no rover-side mask
          default:
            {range_m: 1.0, range_rate_mm_s: 0.1, bias_m: 2.0, interval_s: 60.0, elevation_mask_deg: 0.0, min_range_m: 0.0,
             bias_model: pass, bias_tau_s: 3600.0, bias_growth_m_sqrt_h: 0.0, upload_interval_h: 3.0,
             sat_clock_m: 0.0, sat_clock_model: constant, sat_clock_tau_s: 3600.0, sat_clock_growth_m_sqrt_h: 0.0}
        relay:
          $ref: "#/$defs/aiding_link"
          description: >-
            a mapping of the relay link's keys -- receiver noise 1 m, signal-in-space error
            growing with the age of the navigation message, 1 m after an upload (U) and
            3.2 m/sqrt(h) (ATLAS, NAVIGATION 72(2) navi.701: 20 m at the 95th percentile
            after 10 h and at the 99th after 6 h, both sqrt(age) growth, V/C), uploads every
            3 h (Iess et al., NAVIGATION navi.713: ~3-h message cycle, V), mean over the
            cycle 4.1 m (navi.613's UERE 3.86 m, V), range rate 5 mm/s, every 10 s, mask 5 deg (navi.613)
          default:
            {range_m: 1.0, range_rate_mm_s: 5.0, bias_m: 1.0, interval_s: 10.0, elevation_mask_deg: 5.0, min_range_m: 0.0,
             bias_model: message-age, bias_tau_s: 3600.0, bias_growth_m_sqrt_h: 3.2, upload_interval_h: 3.0,
             sat_clock_m: 0.0, sat_clock_model: constant, sat_clock_tau_s: 3600.0, sat_clock_growth_m_sqrt_h: 0.0}
        beacon:
          $ref: "#/$defs/aiding_link"
          description: >-
            a mapping of the beacon link's keys -- range 1 m, survey bias 0.2 m, every
            second, the radio horizon as mask, none within 200 m of the mast
          default:
            {range_m: 1.0, range_rate_mm_s: 0.0, bias_m: 0.2, interval_s: 1.0, elevation_mask_deg: -90.0, min_range_m: 200.0,
             bias_model: constant, bias_tau_s: 3600.0, bias_growth_m_sqrt_h: 0.0, upload_interval_h: 3.0,
             sat_clock_m: 0.0, sat_clock_model: constant, sat_clock_tau_s: 3600.0, sat_clock_growth_m_sqrt_h: 0.0}
    clock:
      description: a mapping with keys h0, h_minus2, bias_m, drift_m_s (the rover oscillator)
      type: object
      additionalProperties: false
      properties:
        h0:
          description: >-
            a number in [0, 2] (white frequency noise Allan coefficient) -- OCXO class
            8e-20 (Brown & Hwang); a variance cannot be negative; at most 2 s: white frequency noise
            of Allan deviation sqrt(h0 / 2tau) = 1 at tau = 1 s, a 100 % fractional frequency error,
            is no clock
          type: number
          minimum: 0
          maximum: 2
          default: 8.0e-20
          x-unit: s
        h_minus2:
          description: >-
            a number in [0, 0.15] (random-walk frequency noise Allan coefficient) -- OCXO
            class 4e-23 (Brown & Hwang); a variance cannot be negative; at most 0.15 /s: random-walk
            frequency noise of Allan deviation sqrt(2 pi^2 h_-2 tau / 3) = 1 at tau = 1 s (h_-2 = 3
            / 2 pi^2 = 0.152), a 100 % fractional frequency error, is no clock
          type: number
          minimum: 0
          maximum: 0.15
          default: 4.0e-23
          x-unit: 1/s
        bias_m:
          description: >-
            a number in [0, 1e9] (1-sigma initial clock bias times c, in m) -- 1 us; a
            sigma cannot be negative; at most 1e9 m: farther than the Earth (4.06e8 m at lunar
            apogee), longer than any range of the study
          type: number
          minimum: 0
          maximum: 1.0e+9
          default: 300.0
        drift_m_s:
          description: >-
            a number in [0, 2.99792458e8] (1-sigma initial clock drift times c, in m/s) -- 1e-8
            fractional frequency; a sigma cannot be negative; at most c: a fractional frequency
            error of 1
          type: number
          minimum: 0
          maximum: 2.99792458e+8
          default: 3.0
          x-unit: m/s
    relay:
      description: a mapping with keys satellites, a_km, e, inc_deg, argp_deg, phase_deg (synthetic constellation)
      type: object
      additionalProperties: false
      properties:
        satellites:
          description: >-
            an integer in [0, 64] (satellites of the synthetic constellation; 0: none) --
            64 is four times the largest planned lunar constellation
          type: integer
          minimum: 0
          maximum: 64
          default: 8
          x-unit: "1"
        a_km:
          description: >-
            a number in (1737.4, 1000000] (semi-major axis in km) -- above the lunar
            surface; 6143 km is the Stanford LNCSS 12-h frozen orbit
          type: number
          exclusiveMinimum: 1737.4
          maximum: 1000000
          default: 6143.0
        e:
          description: >-
            a number in [0, 0.95] (eccentricity; the periapsis must clear the surface) --
            0.6 is the LNCSS frozen orbit
          type: number
          minimum: 0
          maximum: 0.95
          default: 0.6
          x-unit: "1"
        inc_deg:
          description: a number in [-360, 360] (inclination in degrees) -- 51.7 is the LNCSS orbit
          type: number
          minimum: -360
          maximum: 360
          default: 51.7
        argp_deg:
          description: a number in [-360, 360] (argument of periapsis in degrees) -- 90 is the LNCSS orbit
          type: number
          minimum: -360
          maximum: 360
          default: 90.0
        phase_deg:
          description: a number in [-360, 360] (phase of the first satellite in degrees) -- an angle
          type: number
          minimum: -360
          maximum: 360
          default: 0.0
    beacon:
      description: a mapping with keys north_km, east_km, mast_m, rover_antenna_m (synthetic beacon)
      type: object
      additionalProperties: false
      properties:
        north_km:
          description: >-
            a number in [-1000, 1000] (beacon offset north of the track start in km) --
            far beyond the radio horizon of any mast
          type: number
          minimum: -1000
          maximum: 1000
          default: 0.0
        east_km:
          description: >-
            a number in [-1000, 1000] (beacon offset east of the track start in km) --
            far beyond the radio horizon of any mast
          type: number
          minimum: -1000
          maximum: 1000
          default: 0.0
        mast_m:
          description: >-
            a number in [0, 1000] (beacon mast height in m) -- 10 m and a 2-m rover
            antenna give 8.5 km line of sight; 1 km is beyond any mast
          type: number
          minimum: 0
          maximum: 1000
          default: 10.0
        rover_antenna_m:
          description: a number in [0, 1000] (rover antenna height in m) -- 1 km is beyond any rover
          type: number
          minimum: 0
          maximum: 1000
          default: 2.0
    earth:
      description: a mapping with keys sub_earth_lat_deg, sub_earth_lon_deg (synthetic DSN geometry)
      type: object
      additionalProperties: false
      properties:
        sub_earth_lat_deg:
          description: >-
            a number in [-90, 90] (sub-Earth latitude in degrees) -- a latitude; libration
            keeps it within about 7 deg of 0
          type: number
          minimum: -90
          maximum: 90
          default: 0.0
        sub_earth_lon_deg:
          description: >-
            a number in [-360, 360] (sub-Earth longitude in degrees) -- a longitude;
            libration keeps it within about 8 deg of 0
          type: number
          minimum: -360
          maximum: 360
          default: 0.0
    montecarlo:
      description: >-
        a mapping with keys histories, architectures, tracks, filter, iterations, range_update
        (the aided Monte Carlo)
      type: object
      additionalProperties: false
      properties:
        range_update:
          description: >-
            one of linear, second-order (filter extended: the update of the range rows -- beacon,
            relay, DSN ranges and pseudoranges; linear: the EKF's first-order row; second-order:
            the modified truncated second-order filter, Gelb 1974, Applied Optimal Estimation,
            sec. 6.1, whose range Hessian (I - u u^T) / rho adds tr(H_xx P) / 2 to the predicted
            range and tr(H_xx P H_xx P) / 2 to the innovation variance of the gate and the
            update: the |e_perp|^2 / 2 rho a near-field beacon's linearised row misses; the
            linearised filter shares the covariance analysis' gains and takes linear only;
            lunarnav.aiding.montecarlo.RANGE_UPDATES)
          enum: [linear, second-order]
          default: linear
        iterations:
          description: >-
            an integer in [0, 20] (filter extended: relinearisations of the extended filter's update
            of the odometer rows, whose Jacobian (1 + s) v depends on the state -- the iterated
            EKF, Bell & Cathey 1993; 0: a single update; the scale-factor entry is taken at the
            nominal speed either way; lunarnav.aiding.montecarlo.ITERATIONS)
          type: integer
          minimum: 0
          maximum: 20
          default: 3
          x-unit: "1"
        filter:
          description: >-
            one of extended, linearised (extended: the extended Kalman filter, each history
            propagating its own covariance; linearised: the linearised filter about the
            reference trajectory, every history on the covariance analysis' gains -- second
            order in the navigation error from the first and several times faster, for 1,000+
            histories; lunarnav.study.aiding_config.FILTERS)
          enum: [extended, linearised]
          default: extended
        gains:
          description: >-
            deprecated spelling of filter (own: extended, covariance: linearised), accepted
            with a one-line notice
          enum: [own, covariance]
        histories:
          description: >-
            an integer in [1, 100000] (histories replayed from the scenario cube) -- the cube
            holds the scenario's histories; one aiding job holds every history's errors,
            covariance and NEES at every output sample (22 float64: 64 kB per history at the
            default 60-s outputs over 6 h, 6.4 GB at 100,000, under the 8-GB job default)
          type: integer
          minimum: 1
          maximum: 100000
          default: 100
          x-unit: "1"
        architectures:
          description: a list of IMU architectures of the case (empty for no Monte Carlo)
          type: array
          items: {type: string}
          default: []
        tracks:
          description: a list of tracks of the case (empty for no Monte Carlo)
          type: array
          items: {type: string}
          default: []
  aiding_fault:
    description: >-
      a mapping with keys kind, target, start_s, end_s, rate, size (one measurement fault)
    type: object
    additionalProperties: false
    required: [kind, target]
    properties:
      kind:
        description: >-
          one of dropout, outlier, step, ramp, scale, bias_jump (lost rows; spikes of size sigmas;
          a step of size in the row's SI unit, m for a range; a ramp of size per s; an odometer
          scale change of size, a fraction; a step of size in one IMU bias axis, deg/h for a gyro,
          milli-g for an accelerometer)
        enum: [dropout, outlier, step, ramp, scale, bias_jump]
      target:
        description: >-
          a radio source's name (relay1, relay2, ..., dsn-..., beacon) or a rover sensor
          (odometry, nhc, zupt, zaru, sun, star, vo, dem, zdu); for bias_jump one of gyro_x, gyro_y,
          gyro_z, accel_x, accel_y, accel_z (the instrument and its body axis)
        type: string
      start_s:
        description: >-
          a number in [0, 2592000] (start of the fault's window on the run's clock, s) -- at most
          the longest run, duration_h's 720 h (2,592,000 s)
        type: number
        minimum: 0
        maximum: 2592000
        default: 0.0
      end_s:
        description: >-
          a number in (0, 2592000] or null (end of the window, s; null, the end of the run) -- at
          most the longest run, duration_h's 720 h (2,592,000 s)
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 2592000
        default: null
      rate:
        description: >-
          a number in [0, 1] (dropout, outlier: the probability per row in the window) -- 1,
          every row
        type: number
        minimum: 0
        maximum: 1
        default: 1.0
        x-unit: "1"
      size:
        description: >-
          a number in [-1e9, 1e9] (outlier: sigmas; step: m or m/s or rad; ramp: the same per s;
          scale: a fraction; bias_jump: deg/h in [-3600, 3600] for a gyro, milli-g in [-100, 100]
          for an accelerometer, the ranges of gyro_bias_deg_per_h and accel_bias_mg) -- 0
        type: number
        minimum: -1000000000
        maximum: 1000000000
        default: 0.0
  aiding_case:
    description: a mapping of aiding case keys (scenario, tracks, center_lat_deg, ... and any aiding default)
    type: object
    additionalProperties: false
    properties:
      scenario:
        description: the name of a scenario (a key of scenarios)
        type: string
      tracks:
        description: a non-empty list of tracks of the scenario
        type: array
        minItems: 1
        items: {type: string}
      duration_h: {$ref: "#/$defs/duration_h"}
      center_lat_deg: {$ref: "#/$defs/track_parameters/center_lat_deg"}
      center_lon_deg: {$ref: "#/$defs/track_parameters/center_lon_deg"}
      geometry: {$ref: "#/$defs/aiding_keys/geometry"}
      architectures: {$ref: "#/$defs/aiding_keys/architectures"}
      output_interval_s: {$ref: "#/$defs/aiding_keys/output_interval_s"}
      initial: {$ref: "#/$defs/aiding_keys/initial"}
      alignment_s: {$ref: "#/$defs/aiding_keys/alignment_s"}
      initial_position_sigma_m: {$ref: "#/$defs/aiding_keys/initial_position_sigma_m"}
      initial_velocity_sigma_m_s: {$ref: "#/$defs/aiding_keys/initial_velocity_sigma_m_s"}
      initial_attitude_sigma_deg: {$ref: "#/$defs/aiding_keys/initial_attitude_sigma_deg"}
      initial_heading_sigma_deg: {$ref: "#/$defs/aiding_keys/initial_heading_sigma_deg"}
      converge_threshold_m: {$ref: "#/$defs/aiding_keys/converge_threshold_m"}
      links: {$ref: "#/$defs/aiding_keys/links"}
      clock: {$ref: "#/$defs/aiding_keys/clock"}
      relay: {$ref: "#/$defs/aiding_keys/relay"}
      beacon: {$ref: "#/$defs/aiding_keys/beacon"}
      earth: {$ref: "#/$defs/aiding_keys/earth"}
      montecarlo: {$ref: "#/$defs/aiding_keys/montecarlo"}
      smoother: {$ref: "#/$defs/aiding_keys/smoother"}
      gate: {$ref: "#/$defs/aiding_keys/gate"}
      faults: {$ref: "#/$defs/aiding_keys/faults"}
      rover: {$ref: "#/$defs/aiding_keys/rover"}
      sensitivity:
        description: >-
          a mapping with keys architecture, at_s, variants (covariance analyses of one IMU
          architecture with case keys changed -> results/aiding/{case}/sensitivity.csv)
        type: object
        additionalProperties: false
        required: [variants]
        properties:
          architecture:
            description: an IMU architecture of the case (lunarnav.aiding.trades.trades.ARCHITECTURES)
            type: string
            default: imu+all
          at_s:
            description: >-
              a time in s in (0, the case duration] (when the sigma is read) -- a multiple
              of output_interval_s
            type: number
            exclusiveMinimum: 0
            default: 300
            x-unit: s
          variants:
            description: >-
              a mapping of labels to mappings of aiding keys (dotted, as in sweeps:
              links.relay.bias_m, beacon.north_km, ...; lunarnav.study.aiding_config.parameters())
              to values, or imu to an IMU preset name
            type: object
            minProperties: 1
            additionalProperties:
              type: object
  # ---- end radiometric aiding ----

  sign:
    description: +1 or -1
    enum: [1, -1]

  track_parameters:
    center_lat_deg:
      description: a latitude in degrees in [-90, 90]
      type: number
      minimum: -90
      maximum: 90
    center_lon_deg:
      description: a longitude in degrees in [-360, 360]
      type: number
      minimum: -360
      maximum: 360
    radius_deg:
      description: an angle in degrees in (0, 90] (circle radius or straight half length)
      type: number
      exclusiveMinimum: 0
      maximum: 90
    direction:
      $ref: "#/$defs/sign"
      x-unit: "1"
    azimuth_deg:
      description: an azimuth in degrees (from north, clockwise) in [-360, 360]
      type: number
      minimum: -360
      maximum: 360
    speed_profile:
      description: one of constant, half-sine, trapezoid
      enum: [constant, half-sine, trapezoid]
    ramp_time_s:
      description: >-
        a number of seconds in [0, 2592000] -- at most 30 days, the longest track
      type: number
      minimum: 0
      maximum: 2592000
    turn_duration_s:
      description: >-
        a number of seconds in (0, 2592000] -- at most 30 days, the longest track
      type: number
      exclusiveMinimum: 0
      maximum: 2592000
    turn_direction:
      $ref: "#/$defs/sign"
      x-unit: "1"
    heading_deg:
      description: a heading in degrees (from north, clockwise) in [-360, 360]
      type: number
      minimum: -360
      maximum: 360
    height_m:
      description: >-
        a height in metres above the 1737.4 km reference sphere in [-10000, 11000] -- the
        lunar surface spans about -9.1 km (Antoniadi crater) to +10.8 km (Selenean summit)
      type: number
      minimum: -10000
      maximum: 11000
    error_frame:
      description: one of auto, enu, grid (frame of the east/north/up errors; grid is polar-safe)
      enum: [auto, enu, grid]
    polar_frame_within_km:
      description: >-
        a distance in km in [0, 5460] (error_frame auto uses grid within it of a pole) --
        at most the pole-to-equator distance (pi/2 x 1737.4 km)
      type: number
      minimum: 0
      maximum: 5460

  track_stops:
    description: >-
      a mapping with keys every_s, at_s, for_s, ramp_s, parks_s (rest stops of the rover; the
      same path in the same duration, faster in between: lunarnav.core.tracks.motion_clock)
    type: object
    additionalProperties: false
    properties:
      every_s:
        description: >-
          a number of seconds in [0, 2592000] (a stop begins every every_s; 0: no periodic
          stops) -- at most 30 days, the longest track; at least for_s + 2 ramp_s
        type: number
        minimum: 0
        maximum: 2592000
        default: 0.0
      at_s:
        description: a list of times in s in [0, 2592000] (explicit stop start times)
        type: array
        items: {type: number, minimum: 0, maximum: 2592000}
        default: []
      for_s:
        description: >-
          a number of seconds in (0, 2592000] (time at rest per stop) -- 300 s: a
          rover's stop to image and plan (MER drove in steps of minutes)
        type: number
        exclusiveMinimum: 0
        maximum: 2592000
        default: 300.0
      ramp_s:
        description: >-
          a number of seconds in (0, 3600] (raised-cosine slow-down and start-up) -- 30 s
          stops a 4 m/s rover at 0.21 m/s^2 peak (V pi / (2 ramp_s)), an eighth of lunar g
        type: number
        exclusiveMinimum: 0
        maximum: 3600
        default: 30.0
      parks_s:
        description: >-
          a list of [start_s, for_s] pairs in s (parks of their own length: the rover parked
          overnight or for a communications pass between the driving shifts of a multi-day
          traverse, with the same ramps; a periodic stop that would overlap a park is not made)
        type: array
        items:
          type: array
          minItems: 2
          maxItems: 2
          items: {type: number, minimum: 0, maximum: 2592000}
        default: []

  track_drape:
    description: >-
      a mapping with keys dem, sha256sums, smoothing_m, max_slope_deg (the track draped on the
      DEM: its height and attitude follow the ground, lunarnav.terrain.drape; absent: the
      smooth sphere, today's track bit for bit)
    type: object
    additionalProperties: false
    properties:
      dem:
        description: >-
          south-pole (the shipped 40-m and 200-m south-pole grids and LOLA LDEM_4,
          lunarnav.terrain.bundled; finest wins) or a list of DEM files (PDS3 .LBL labels,
          NetCDF .nc polar-stereographic grids with a CF grid_mapping, GeoTIFF .tif/.tiff
          polar-stereographic or equirectangular tiles, lunarnav.terrain.geotiff), finest
          wins -- the DEM must cover the whole path (checked at planning)
        default: south-pole
        anyOf:
          - {const: south-pole}
          - {type: array, minItems: 1, items: {type: string, minLength: 1}}
      sha256sums:
        description: a SHA256SUMS file checking the DEM files on load (optional)
        type: string
        minLength: 1
      smoothing_m:
        description: >-
          the smoothing length along the track in metres, in (0, 10000] (default: the cell of
          the finest DEM under the path) -- one cell removes the interpolant's cell-edge kinks
          and keeps what the DEM resolves; beyond 10 km (a bit more than one LDEM_4 cell) the
          track would no longer follow the terrain it is draped on
        type: number
        exclusiveMinimum: 0
        maximum: 10000
      max_slope_deg:
        description: >-
          the steepest slope the track may drive in degrees, in (0, 90) (default
          lunarnav.terrain.drape.MAX_SLOPE, 25 deg) -- checked at planning against the DEM's
          own slope and the smoothed surface's along the whole path; 25 deg is a
          VIPER-class rover's limit (issue 27)
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 90

  duration_h:
    description: >-
      a number of hours in (0, 720] -- a rover traverse on one charge of daylight: a
      lunar day is 709 h; an unaided IMU far beyond that is outside the model
    type: number
    exclusiveMinimum: 0
    maximum: 720

  track:
    description: a mapping of track parameters (preset, kind, center_lat_deg, ...)
    type: object
    additionalProperties: false
    properties:
      preset:
        description: a track preset (circle, straight, static, leg, or one of them at a site, e.g. circle-south-pole)
        pattern: "^(circle|straight|static|leg)(-(south-pole|connecting-ridge|far-side))?$"
      kind:
        description: one of circle, straight, static, leg (one way along the straight segment)
        enum: [circle, straight, static, leg]
      duration_h:
        $ref: "#/$defs/duration_h"
        description: >-
          a number of hours in (0, 720] (the track's lap or out-and-back time) -- a lunar
          day is 709 h
      center_lat_deg: {$ref: "#/$defs/track_parameters/center_lat_deg"}
      center_lon_deg: {$ref: "#/$defs/track_parameters/center_lon_deg"}
      radius_deg: {$ref: "#/$defs/track_parameters/radius_deg"}
      direction: {$ref: "#/$defs/track_parameters/direction"}
      azimuth_deg: {$ref: "#/$defs/track_parameters/azimuth_deg"}
      speed_profile: {$ref: "#/$defs/track_parameters/speed_profile"}
      ramp_time_s: {$ref: "#/$defs/track_parameters/ramp_time_s"}
      turn_duration_s: {$ref: "#/$defs/track_parameters/turn_duration_s"}
      turn_direction: {$ref: "#/$defs/track_parameters/turn_direction"}
      heading_deg: {$ref: "#/$defs/track_parameters/heading_deg"}
      height_m: {$ref: "#/$defs/track_parameters/height_m"}
      error_frame: {$ref: "#/$defs/track_parameters/error_frame"}
      polar_frame_within_km: {$ref: "#/$defs/track_parameters/polar_frame_within_km"}
      stops: {$ref: "#/$defs/track_stops"}
      drape: {$ref: "#/$defs/track_drape"}

  tau:
    description: >-
      a number of seconds in [1, 10000000] -- a Gauss-Markov correlation time of at least
      the slowest IMU interval (1 s at 1 Hz) and at most ~4 months (longer is a constant
      bias: use the *_bias key)
    type: number
    minimum: 1
    maximum: 10000000

  imu_mapping:
    description: a mapping of IMU error parameters in engineering units (optionally with preset)
    type: object
    additionalProperties: false
    properties:
      preset:
        description: an IMU preset name (lunarnav.core.imu.PRESETS)
        type: string
      gyro_bias_deg_per_h:
        description: >-
          a 1-sigma gyro bias in deg/h in [0, 3600] -- 3600 deg/h (1 deg/s) is the worst
          consumer MEMS gyro; navigation grade is 0.01
        type: number
        minimum: 0
        maximum: 3600
      gyro_scale_factor_ppm:
        description: >-
          a 1-sigma gyro scale factor error in ppm in [0, 10000] -- 1 % is the worst MEMS
          part; the paper's IMU has 33
        type: number
        minimum: 0
        maximum: 10000
      gyro_arw_deg_per_sqrt_h:
        description: >-
          a gyro angle random walk in deg/sqrt(h) in [0, 10] -- consumer MEMS gyros are
          0.1-1 deg/sqrt(h); 10 is beyond any inertial part
        type: number
        minimum: 0
        maximum: 10
      gyro_nonorthogonality_ppm:
        description: >-
          a 1-sigma gyro axis non-orthogonality in ppm (micro-rad) in [0, 10000] -- 1 %
          (0.57 deg) is the worst MEMS triad; the error model is small-angle
        type: number
        minimum: 0
        maximum: 10000
      gyro_bias_instability_deg_per_h:
        description: >-
          a gyro bias instability (Gauss-Markov sigma) in deg/h in [0, 3600] -- as the
          gyro bias
        type: number
        minimum: 0
        maximum: 3600
      gyro_bias_tau_s:
        $ref: "#/$defs/tau"
      accel_bias_mg:
        description: >-
          a 1-sigma accelerometer bias in milli-g in [0, 100] -- beyond 100 mg there is no
          MEMS part; the paper's IMU has 0.06
        type: number
        minimum: 0
        maximum: 100
      accel_scale_factor_ppm:
        description: >-
          a 1-sigma accelerometer scale factor error in ppm in [0, 10000] -- 1 % is the
          worst MEMS part; the paper's IMU has 100
        type: number
        minimum: 0
        maximum: 10000
      accel_vrw_m_per_s_per_sqrt_h:
        description: >-
          an accelerometer velocity random walk in m/s/sqrt(h) in [0, 10] -- consumer MEMS
          parts are 0.1-0.5 m/s/sqrt(h); 10 is beyond any inertial part
        type: number
        minimum: 0
        maximum: 10
      accel_nonorthogonality_ppm:
        description: >-
          a 1-sigma accelerometer axis non-orthogonality in ppm (micro-rad) in [0, 10000]
          -- 1 % (0.57 deg) is the worst MEMS triad; the error model is small-angle
        type: number
        minimum: 0
        maximum: 10000
      accel_bias_instability_mg:
        description: >-
          an accelerometer bias instability (Gauss-Markov sigma) in milli-g in [0, 100] --
          as the accelerometer bias
        type: number
        minimum: 0
        maximum: 100
      accel_bias_tau_s:
        $ref: "#/$defs/tau"
      misalignment_arcsec:
        description: >-
          a 1-sigma gyro-to-accelerometer misalignment in arcsec in [0, 3600] -- 1 deg;
          beyond it the small-angle error model (paper eq. 4) no longer holds
        type: number
        minimum: 0
        maximum: 3600
      initial_attitude_arcsec:
        description: >-
          a 1-sigma initial attitude error in arcsec in [0, 3600] -- 1 deg; beyond it the
          small-angle error model (and the LinCov) no longer holds
        type: number
        minimum: 0
        maximum: 3600

  scenario:
    description: a mapping of scenario keys (tracks, histories, imu, duration_h, ...)
    type: object
    additionalProperties: false
    required: [tracks]
    properties:
      tracks:
        description: >-
          a non-empty list of track names (circle, straight, static or names under
          tracks) or a mapping of track names to track parameters (empty: the preset)
        anyOf:
          - type: array
            minItems: 1
            uniqueItems: true
            items:
              $ref: "#/$defs/name"
          - type: object
            minProperties: 1
            propertyNames: {$ref: "#/$defs/name"}
            additionalProperties:
              description: a mapping of track parameters, or empty (null) for the preset of that name
              anyOf:
                - type: "null"
                - $ref: "#/$defs/track"
      histories:
        description: >-
          an integer in [1, 1000000] -- 1e6 histories resolve a 3-sigma bound to 0.1 %;
          the resource check (limits) decides what this machine can hold
        type: integer
        minimum: 1
        maximum: 1000000
        default: 20
        x-unit: "1"
      imu:
        description: an IMU preset name (lunarnav.core.imu.PRESETS) or a mapping of engineering error parameters
        anyOf:
          - type: string
          - $ref: "#/$defs/imu_mapping"
        default: paper-best-case
      duration_h:
        $ref: "#/$defs/duration_h"
        default: 6
      rate_hz:
        description: >-
          a rate in Hz in [0.1, 1000] -- below 0.1 Hz the rover's turns are not resolved;
          strapdown IMUs output 100-1000 Hz at most
        type: number
        minimum: 0.1
        maximum: 1000
        default: 1
      vertical:
        description: one of surface, free
        enum: [surface, free]
        default: surface
      histories_per_job:
        description: >-
          an integer in [1, 100000] (histories propagated per job) -- one job holds this
          many histories in memory (the resource check bounds the product)
        type: integer
        minimum: 1
        maximum: 100000
        default: 10
        x-unit: "1"
      # sky geometry: the scenario's own t = 0, and whether it gets results/sky/
      epoch: {$ref: "#/$defs/iso_utc"}
      sky:
        description: true or false (write results/sky/<scenario>/<track>.nc)
        type: boolean
      imu_study:
        description: >-
          true or false (false: the default run builds only the scenario's sky files and
          aiding cases, not its IMU Monte Carlo products -- figures, cube, tables, LinCov,
          budget, maxima, Allan, archive, REPORT; a target named on the command line still
          builds; lunarnav.study.scenario.Scenario.imu_study)
        type: boolean
        default: true
      terrain:
        description: >-
          none (the smooth sphere) or a mapping {dem, disc, antenna_height_m, mask_spacing_m}
          as sky.terrain, for this scenario's sky and aiding geometry only; absent: the global
          sky.terrain (lunarnav.study.sky_config.scenario_sky)
        anyOf:
          - {const: none}
          - $ref: "#/$defs/sky_terrain"
      # track parameters applied to every track of the scenario (sweep-friendly)
      center_lat_deg: {$ref: "#/$defs/track_parameters/center_lat_deg"}
      center_lon_deg: {$ref: "#/$defs/track_parameters/center_lon_deg"}
      radius_deg: {$ref: "#/$defs/track_parameters/radius_deg"}
      direction: {$ref: "#/$defs/track_parameters/direction"}
      azimuth_deg: {$ref: "#/$defs/track_parameters/azimuth_deg"}
      speed_profile: {$ref: "#/$defs/track_parameters/speed_profile"}
      ramp_time_s: {$ref: "#/$defs/track_parameters/ramp_time_s"}
      turn_duration_s: {$ref: "#/$defs/track_parameters/turn_duration_s"}
      turn_direction: {$ref: "#/$defs/track_parameters/turn_direction"}
      heading_deg: {$ref: "#/$defs/track_parameters/heading_deg"}
      height_m: {$ref: "#/$defs/track_parameters/height_m"}
      stops: {$ref: "#/$defs/track_stops"}
      drape: {$ref: "#/$defs/track_drape"}
      # initial navigation knowledge of the IMU-only LinCov and Monte Carlo (issue 18.2;
      # lunarnav.core.initial_knowledge); all 0 (the default): the paper's known start
      initial: {$ref: "#/$defs/initial"}
      # ---- archive helper: storage settings of the Monte Carlo errors (lunarnav.io.storage) ----
      archive: {$ref: "#/$defs/archive"}
      # ---- end archive helper ----

  initial:
    # 1-sigma initial navigation errors of a scenario. Welch & Connolly (2006,
    # NASA/TM-2006-214354) start every history from the true position, velocity and
    # attitude (only the IMU's own initial attitude error): 0 is their assumption (verified).
    description: a mapping of initial 1-sigma navigation errors (position_m, velocity_m_s, level_deg, heading_deg)
    type: object
    additionalProperties: false
    properties:
      position_m:
        description: >-
          a number in [0, 1e6] (1-sigma initial position error per east/north/up axis in m,
          horizontal only in surface mode; 0: the paper's known start) -- a sigma cannot be
          negative, and beyond 1000 km the linear error model means nothing
        type: number
        minimum: 0
        maximum: 1.0e+6
        default: 0.0
      velocity_m_s:
        description: >-
          a number in [0, 1000] (1-sigma initial Moon-relative velocity error per axis in
          m/s, horizontal only in surface mode; 0: the paper's known start) -- a sigma cannot
          be negative
        type: number
        minimum: 0
        maximum: 1000
        default: 0.0
      level_deg:
        description: >-
          a number in [0, 90] (1-sigma initial level (tilt about east and north) error in
          degrees beyond the IMU's initial attitude error; 0: none) -- a small-angle error model
        type: number
        minimum: 0
        maximum: 90
        default: 0.0
      heading_deg:
        description: >-
          a number in [0, 90] (1-sigma initial heading error in degrees beyond the IMU's
          initial attitude error; 0: none) -- a small-angle error model
        type: number
        minimum: 0
        maximum: 90
        default: 0.0

  # ---- archive helper: the `archive:` mapping of a scenario (lunarnav.io.storage; defaults
  # and allowed values live there, the cross-key checks too: store_every_s against the grid,
  # significant_digits against dtype and quantize_mode) ----
  archive:
    description: a mapping of storage settings (dtype, codec, level, shuffle, significant_digits, quantize_mode, store_every_s, variables)
    type: object
    additionalProperties: false
    properties:
      dtype:
        description: one of float64, float32 (float32 keeps 24 significant bits)
        enum: [float64, float32]
      codec:
        description: one of none, zlib, zstd, blosc_lz4, blosc_zstd (zstd and blosc need netCDF-C >= 4.9 with the HDF5 filter plugins to read)
        enum: [none, zlib, zstd, blosc_lz4, blosc_zstd]
      level:
        description: an integer compression level in [0, 22]
        type: integer
        minimum: 0
        maximum: 22
      shuffle:
        description: true or false (HDF5 byte shuffle before compression)
        type: boolean
      significant_digits:
        description: null or an integer >= 1 (decimal digits for BitGroom/GranularBitRound, bits for BitRound)
        type: [integer, "null"]
        minimum: 1
      quantize_mode:
        description: one of BitGroom, GranularBitRound, BitRound
        enum: [BitGroom, GranularBitRound, BitRound]
      store_every_s:
        description: a stored time step in seconds > 0 (a whole number of IMU intervals dividing the run)
        type: number
        exclusiveMinimum: 0
      variables:
        description: a non-empty list of position_error, velocity_error, attitude_error
        type: array
        minItems: 1
        uniqueItems: true
        items:
          enum: [position_error, velocity_error, attitude_error]
  # ---- end archive helper ----
      error_frame: {$ref: "#/$defs/track_parameters/error_frame"}
      polar_frame_within_km: {$ref: "#/$defs/track_parameters/polar_frame_within_km"}

  sweep_value:
    # Numeric-looking strings (YAML 1.1 reads 1e-3 as a string) are turned into numbers
    # by lunarnav.study.config before this check (lunarnav.study.config.numeric_sweep_values).
    description: a number or a name of 1 to 64 letters, digits, '_', '.', '+', '-'
    anyOf:
      - type: number
      - type: string
        pattern: "^[A-Za-z0-9_.+-]{1,64}$"

  sweep:
    description: a mapping with keys base, method, grid (and optional tracks, fixed, aiding)
    type: object
    additionalProperties: false
    required: [base, method, grid]
    properties:
      base:
        description: the name of a scenario (a key of scenarios)
        type: string
      method:
        description: one of lincov, montecarlo, aiding
        enum: [lincov, montecarlo, aiding]
      aiding:
        description: a mapping with keys case (an aiding case) and architecture (method aiding only)
        type: object
      tracks:
        description: a non-empty list of track names (the tracks of every point)
        type: array
        minItems: 1
        uniqueItems: true
        items:
          $ref: "#/$defs/name"
      fixed:
        description: a mapping of parameter names (scenario keys or imu.<key>) to single values
        type: object
        additionalProperties:
          $ref: "#/$defs/sweep_value"
      grid:
        description: a non-empty mapping of parameter names (scenario keys or imu.<key>) to lists of values
        type: object
        minProperties: 1
        additionalProperties:
          description: a non-empty list of numbers or names
          type: array
          minItems: 1
          items:
            $ref: "#/$defs/sweep_value"
