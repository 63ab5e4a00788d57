# tsattitude-sim devices --config config/sim-devices.yaml — every key is optional (docs/simulator.md).
# link_dir: /run/tsattitude-sim   # where the stable pty symlinks go (default: a fresh /tmp folder)
world:                  # DefaultWorld geometry, used until the bench physics is plugged in
  prism_distance_m: 8.0
  hz_rad: 0.5
  v_rad: 1.5707963267948966
  temperature_c: 20.0
total_station:          # GeoCOM over a pty
  instrument_name: "TS15 R400 (tsattitude-sim)"
  serial_number: 1234567
  angle_noise_rad: 4.85e-6      # 1 arc second
  distance_noise_m: 0.0006
  measurement_latency_ms: 20
  fine_adjust_latency_ms: 300
  seed: 1
inclinometer:           # over a pty
  protocol: jewell-ascii        # or bcd68, or nivel (range then defaults to 3 mrad)
  format: sim                   # jewell-ascii only: sim or xdr
  xdr_order: y-first            # or x-first
  noise_deg: 0.0025
  range_deg: 15.0
  serial: N1212
  address: 0                    # bcd68 address
  latency_ms: 10
  seed: 2
table:                  # ACL over TCP on 127.0.0.1
  port: 0                       # 0 = ephemeral (printed); a real controller listens on 9878
  framing: line                 # or prefixed (an assumed layout, docs/devices.md B §6.1)
  mode_answer: letters          # or words ("Position")
  max_rate_deg_s: 20.0
  max_accel_deg_s2: 40.0
