# railvib train database (package data, read by railvib.vehicle).
#
# Vehicle parameters: thesis Table 6-4 (Thalys), 7-4 (Eurostar), 7-5 (freight),
# 7-6 (ICE), 7-7 (T2000 tram), converted to SI (MN/m -> N/m, kNs/m -> N s/m).
# Column meaning (docs/train_and_rail.md "Vehicle tables"; key names carry it):
#   car_body_mass_kg      mass of ONE car body (whole body, both rails)
#   bogie_mass_kg         mass of ONE bogie frame
#   wheelset_mass_kg      mass of ONE wheelset (both wheels; for the T2000
#                         "trailer wheels" one pair of independent wheels)
#   k1_*, c1_*            primary suspension of ONE wheelset (both axle boxes)
#   k2_*, c2_*            secondary suspension of ONE bogie (both sides)
# The thesis does not say per what k1, c1, k2, c2 are given; the per-wheelset /
# per-bogie reading is an ASSUMPTION (with the wheels held fixed it gives car-body
# bounce frequencies of 0.66-1.45 Hz for the passenger trains, 1.6 Hz for the
# freight wagon). railvib.vehicle halves everything for the half (one-rail) model.
#
# Layout ("Figures 6-1, 7-3 to 7-6 are missing"): built from the literature
# (docs/train_and_rail.md "Train layouts"). Running order, first car first.
#   bodies:  each car body, its row (type), length, and the indices of the
#            bogies carrying it (2 = spread equally over both, 1 = all on one).
#   bogies:  each bogie, its row (type: bogie mass, wheelset mass, k1, c1, k2,
#            c2), centre_m = distance of the bogie centre BEHIND the train's first
#            axle (first axle at 0, positive backwards), wheelbase_m; optional
#            axle_types (front axle first) overrides the row of each axle's
#            wheelset mass and primary suspension.
#   first_axle_from_front_m: distance from the train's front end to its first
#            axle (only used for the train length and the body extents).
# Every number marked ASSUMPTION is not printed in the thesis. Bogie lines are
# tagged [LITERATURE] (position from the literature, docs/train_and_rail.md) or
# [ASSUMED] (position derived from assumed car lengths / bogie spacings).
schema_version: 1
trains:
  thalys:
    description: Thalys PBKA high-speed train (TGV Reseau family), 2 traction cars + 8 articulated trailers
    sources:
      - thesis Table 6-4 (after Kouroussis et al. [45]); Table 7-8 (4309 kN, 26 axles)
      - layout from Degrande & Schillemans (2001), see docs/train_and_rail.md "Train layouts"
    # Table 7-8 check: 2 x (53442 + 2 x 3261 + 4 x 2009) + 2 x 34676 + 6 x 28500
    #   + 2 x (8156 + 2 x 2009) + 7 x (1400 + 2 x 2050) = 439200 kg = 4308.6 kN.
    # The side-car row's bogie (8156 kg) is the side car's own (non-articulated)
    # bogie next to the traction car; the 7 Jacobs bogies take the central-car row.
    first_axle_from_front_m: 2.575  # ASSUMPTION: (22.15 - 14.0)/2 - 1.5, bogie centres symmetric in the traction car
    car_types:
      traction: {car_body_mass_kg: 53442.0, bogie_mass_kg: 3261.0, wheelset_mass_kg: 2009.0,
                k1_n_m_per_wheelset: 2090000.0, c1_n_s_m_per_wheelset: 40000.0,
                k2_n_m_per_bogie: 2450000.0, c2_n_s_m_per_bogie: 40000.0}
      side: {car_body_mass_kg: 34676.0, bogie_mass_kg: 8156.0, wheelset_mass_kg: 2009.0,
            k1_n_m_per_wheelset: 2090000.0, c1_n_s_m_per_wheelset: 40000.0,
            k2_n_m_per_bogie: 2450000.0, c2_n_s_m_per_bogie: 40000.0}
      central: {car_body_mass_kg: 28500.0, bogie_mass_kg: 1400.0, wheelset_mass_kg: 2050.0,
               k1_n_m_per_wheelset: 1630000.0, c1_n_s_m_per_wheelset: 40000.0,
               k2_n_m_per_bogie: 930000.0, c2_n_s_m_per_bogie: 40000.0}
    # train length 200.19 m (literature: 200.19 m)
    bodies:
      - {type: traction, length_m: 22.15, bogies: [0, 1]}  # T1, -2.575 .. 19.575 m
      - {type: side, length_m: 21.845, bogies: [2, 3]}  # R1 side car, 19.575 .. 41.42 m
      - {type: central, length_m: 18.7, bogies: [3, 4]}  # R2 central car, 41.42 .. 60.12 m
      - {type: central, length_m: 18.7, bogies: [4, 5]}  # R3 central car, 60.12 .. 78.82 m
      - {type: central, length_m: 18.7, bogies: [5, 6]}  # R4 central car, 78.82 .. 97.52 m
      - {type: central, length_m: 18.7, bogies: [6, 7]}  # R5 central car, 97.52 .. 116.22 m
      - {type: central, length_m: 18.7, bogies: [7, 8]}  # R6 central car, 116.22 .. 134.92 m
      - {type: central, length_m: 18.7, bogies: [8, 9]}  # R7 central car, 134.92 .. 153.62 m
      - {type: side, length_m: 21.845, bogies: [9, 10]}  # R8 side car, 153.62 .. 175.465 m
      - {type: traction, length_m: 22.15, bogies: [11, 12]}  # T2, 175.465 .. 197.615 m
    bogies:
      - {type: traction, centre_m: 1.5, wheelbase_m: 3.0}  # [LITERATURE] T1 front bogie (literature: axles 0, 3)
      - {type: traction, centre_m: 15.5, wheelbase_m: 3.0}  # [LITERATURE] T1 rear bogie, 14.0 m behind (axles 14, 17)
      - {type: side, centre_m: 22.72, wheelbase_m: 3.0}  # [LITERATURE] R1 own bogie (literature: axles 21.22, 24.22)
      - {type: central, centre_m: 41.42, wheelbase_m: 3.0}  # [LITERATURE] Jacobs bogie 1 (41.42 + 18.7 x 0, axles +-1.5)
      - {type: central, centre_m: 60.12, wheelbase_m: 3.0}  # [LITERATURE] Jacobs bogie 2 (41.42 + 18.7 x 1, axles +-1.5)
      - {type: central, centre_m: 78.82, wheelbase_m: 3.0}  # [LITERATURE] Jacobs bogie 3 (41.42 + 18.7 x 2, axles +-1.5)
      - {type: central, centre_m: 97.52, wheelbase_m: 3.0}  # [LITERATURE] Jacobs bogie 4 (41.42 + 18.7 x 3, axles +-1.5)
      - {type: central, centre_m: 116.22, wheelbase_m: 3.0}  # [LITERATURE] Jacobs bogie 5 (41.42 + 18.7 x 4, axles +-1.5)
      - {type: central, centre_m: 134.92, wheelbase_m: 3.0}  # [LITERATURE] Jacobs bogie 6 (41.42 + 18.7 x 5, axles +-1.5)
      - {type: central, centre_m: 153.62, wheelbase_m: 3.0}  # [LITERATURE] Jacobs bogie 7 (41.42 + 18.7 x 6, axles +-1.5)
      - {type: side, centre_m: 172.32, wheelbase_m: 3.0}  # [LITERATURE] R8 own bogie (literature: axles 170.82, 173.82)
      - {type: traction, centre_m: 179.54, wheelbase_m: 3.0}  # [LITERATURE] T2 front bogie (axles 178.04, 181.04)
      - {type: traction, centre_m: 193.54, wheelbase_m: 3.0}  # [LITERATURE] T2 rear bogie (axles 192.04, 195.04)
  eurostar:
    description: Eurostar (Class 373) high-speed train, 2 traction cars + 2 half-sets of 9 articulated trailers
    sources:
      - thesis Table 7-4 (after Kouroussis et al. [45]); Table 7-8 (7664 kN, 48 axles)
      - layout per docs/train_and_rail.md "Train layouts" (traction cars as Thalys; 24 bogies)
    # ASSUMPTION (mass rows): only the two trailers next to the traction cars (R1,
    # R18) use the side-car row (their own bogie, 9440 kg, is the Eurostar motor
    # bogie); the inner end cars of the half-sets (R9, R10) use the central-car row
    # for body and end bogie. This reproduces Table 7-8: 781236 kg = 7663.9 kN.
    # (Side-car rows for R9/R10 as well would give 7935.7 kN, +3.5 %.)
    # ASSUMPTION (geometry): trailer lengths and bogie offsets as the Thalys side
    # (21.845 m, own bogie 3.145 m from the car end) and central (18.7 m) cars,
    # wheelbase 3.0 m everywhere; gives 393.48 m (literature: about 393.7 m).
    first_axle_from_front_m: 2.575  # ASSUMPTION: as Thalys
    car_types:
      traction: {car_body_mass_kg: 54166.0, bogie_mass_kg: 3075.0, wheelset_mass_kg: 2046.0,
                k1_n_m_per_wheelset: 2630000.0, c1_n_s_m_per_wheelset: 12000.0,
                k2_n_m_per_bogie: 3260000.0, c2_n_s_m_per_bogie: 90000.0}
      side: {car_body_mass_kg: 33854.0, bogie_mass_kg: 9440.0, wheelset_mass_kg: 2046.0,
            k1_n_m_per_wheelset: 2200000.0, c1_n_s_m_per_wheelset: 12000.0,
            k2_n_m_per_bogie: 910000.0, c2_n_s_m_per_bogie: 2000.0}
      central: {car_body_mass_kg: 27083.0, bogie_mass_kg: 2360.0, wheelset_mass_kg: 2046.0,
               k1_n_m_per_wheelset: 2070000.0, c1_n_s_m_per_wheelset: 12000.0,
               k2_n_m_per_bogie: 610000.0, c2_n_s_m_per_bogie: 4000.0}
    # train length 393.48 m
    bodies:
      - {type: traction, length_m: 22.15, bogies: [0, 1]}  # T1, -2.575 .. 19.575 m
      - {type: side, length_m: 21.845, bogies: [2, 3]}  # R1 side car (next to T1), 19.575 .. 41.42 m
      - {type: central, length_m: 18.7, bogies: [3, 4]}  # R2 central car, 41.42 .. 60.12 m
      - {type: central, length_m: 18.7, bogies: [4, 5]}  # R3 central car, 60.12 .. 78.82 m
      - {type: central, length_m: 18.7, bogies: [5, 6]}  # R4 central car, 78.82 .. 97.52 m
      - {type: central, length_m: 18.7, bogies: [6, 7]}  # R5 central car, 97.52 .. 116.22 m
      - {type: central, length_m: 18.7, bogies: [7, 8]}  # R6 central car, 116.22 .. 134.92 m
      - {type: central, length_m: 18.7, bogies: [8, 9]}  # R7 central car, 134.92 .. 153.62 m
      - {type: central, length_m: 18.7, bogies: [9, 10]}  # R8 central car, 153.62 .. 172.32 m
      - {type: central, length_m: 21.845, bogies: [10, 11]}  # R9 half-set inner end car, central-car masses (ASSUMPTION), 172.32 .. 194.165 m
      - {type: central, length_m: 21.845, bogies: [12, 13]}  # R10 half-set inner end car, central-car masses (ASSUMPTION), 194.165 .. 216.01 m
      - {type: central, length_m: 18.7, bogies: [13, 14]}  # R11 central car, 216.01 .. 234.71 m
      - {type: central, length_m: 18.7, bogies: [14, 15]}  # R12 central car, 234.71 .. 253.41 m
      - {type: central, length_m: 18.7, bogies: [15, 16]}  # R13 central car, 253.41 .. 272.11 m
      - {type: central, length_m: 18.7, bogies: [16, 17]}  # R14 central car, 272.11 .. 290.81 m
      - {type: central, length_m: 18.7, bogies: [17, 18]}  # R15 central car, 290.81 .. 309.51 m
      - {type: central, length_m: 18.7, bogies: [18, 19]}  # R16 central car, 309.51 .. 328.21 m
      - {type: central, length_m: 18.7, bogies: [19, 20]}  # R17 central car, 328.21 .. 346.91 m
      - {type: side, length_m: 21.845, bogies: [20, 21]}  # R18 side car (next to T2), 346.91 .. 368.755 m
      - {type: traction, length_m: 22.15, bogies: [22, 23]}  # T2, 368.755 .. 390.905 m
    bogies:
      - {type: traction, centre_m: 1.5, wheelbase_m: 3.0}  # [ASSUMED] T1 front bogie
      - {type: traction, centre_m: 15.5, wheelbase_m: 3.0}  # [ASSUMED] T1 rear bogie
      - {type: side, centre_m: 22.72, wheelbase_m: 3.0}  # [ASSUMED] R1 own (motor) bogie
      - {type: central, centre_m: 41.42, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R1/R2
      - {type: central, centre_m: 60.12, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R2/R3
      - {type: central, centre_m: 78.82, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R3/R4
      - {type: central, centre_m: 97.52, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R4/R5
      - {type: central, centre_m: 116.22, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R5/R6
      - {type: central, centre_m: 134.92, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R6/R7
      - {type: central, centre_m: 153.62, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R7/R8
      - {type: central, centre_m: 172.32, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R8/R9
      - {type: central, centre_m: 191.02, wheelbase_m: 3.0}  # [ASSUMED] R9 own end bogie, central-car row (ASSUMPTION)
      - {type: central, centre_m: 197.31, wheelbase_m: 3.0}  # [ASSUMED] R10 own end bogie, central-car row (ASSUMPTION)
      - {type: central, centre_m: 216.01, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R10/R11
      - {type: central, centre_m: 234.71, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R11/R12
      - {type: central, centre_m: 253.41, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R12/R13
      - {type: central, centre_m: 272.11, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R13/R14
      - {type: central, centre_m: 290.81, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R14/R15
      - {type: central, centre_m: 309.51, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R15/R16
      - {type: central, centre_m: 328.21, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R16/R17
      - {type: central, centre_m: 346.91, wheelbase_m: 3.0}  # [ASSUMED] Jacobs bogie R17/R18
      - {type: side, centre_m: 365.61, wheelbase_m: 3.0}  # [ASSUMED] R18 own (motor) bogie
      - {type: traction, centre_m: 372.83, wheelbase_m: 3.0}  # [ASSUMED] T2 front bogie
      - {type: traction, centre_m: 386.83, wheelbase_m: 3.0}  # [ASSUMED] T2 rear bogie
  ice:
    description: German Intercity Express (ICE 1 type), 2 traction cars + 6 coaches, all four-axle
    sources:
      - thesis Table 7-6 (after Kouroussis et al. [45]); Table 7-8 (4115 kN, 32 axles)
      - layout per docs/train_and_rail.md "Train layouts"
    # Table 7-8 check: 2 x (50000 + 2 x 5154 + 4 x 1600) + 6 x (35000 + 2 x 2840
    #   + 4 x 1750) = 419496 kg = 4115.3 kN. The "side cars" row is the coaches.
    # ASSUMPTION: traction car 20.9 m, bogie centres 11.46 m, wheelbase 3.0 m;
    # coaches 26.4 m, bogie centres 19.0 m, wheelbase 2.5 m (literature: "about");
    # bogie centres symmetric in each car; order T + 6 coaches + T.
    first_axle_from_front_m: 3.22  # ASSUMPTION: (20.9 - 11.46)/2 - 1.5
    car_types:
      traction: {car_body_mass_kg: 50000.0, bogie_mass_kg: 5154.0, wheelset_mass_kg: 1600.0,
                k1_n_m_per_wheelset: 4300000.0, c1_n_s_m_per_wheelset: 24000.0,
                k2_n_m_per_bogie: 1430000.0, c2_n_s_m_per_bogie: 70000.0}
      side: {car_body_mass_kg: 35000.0, bogie_mass_kg: 2840.0, wheelset_mass_kg: 1750.0,
            k1_n_m_per_wheelset: 1400000.0, c1_n_s_m_per_wheelset: 120000.0,
            k2_n_m_per_bogie: 450000.0, c2_n_s_m_per_bogie: 40000.0}  # the coaches
    # train length 200.2 m
    bodies:
      - {type: traction, length_m: 20.9, bogies: [0, 1]}  # T1, -3.22 .. 17.68 m
      - {type: side, length_m: 26.4, bogies: [2, 3]}  # coach 1, 17.68 .. 44.08 m
      - {type: side, length_m: 26.4, bogies: [4, 5]}  # coach 2, 44.08 .. 70.48 m
      - {type: side, length_m: 26.4, bogies: [6, 7]}  # coach 3, 70.48 .. 96.88 m
      - {type: side, length_m: 26.4, bogies: [8, 9]}  # coach 4, 96.88 .. 123.28 m
      - {type: side, length_m: 26.4, bogies: [10, 11]}  # coach 5, 123.28 .. 149.68 m
      - {type: side, length_m: 26.4, bogies: [12, 13]}  # coach 6, 149.68 .. 176.08 m
      - {type: traction, length_m: 20.9, bogies: [14, 15]}  # T2, 176.08 .. 196.98 m
    bogies:
      - {type: traction, centre_m: 1.5, wheelbase_m: 3.0}  # [ASSUMED] T1 front bogie
      - {type: traction, centre_m: 12.96, wheelbase_m: 3.0}  # [ASSUMED] T1 rear bogie
      - {type: side, centre_m: 21.38, wheelbase_m: 2.5}  # [ASSUMED] coach 1 front bogie
      - {type: side, centre_m: 40.38, wheelbase_m: 2.5}  # [ASSUMED] coach 1 rear bogie
      - {type: side, centre_m: 47.78, wheelbase_m: 2.5}  # [ASSUMED] coach 2 front bogie
      - {type: side, centre_m: 66.78, wheelbase_m: 2.5}  # [ASSUMED] coach 2 rear bogie
      - {type: side, centre_m: 74.18, wheelbase_m: 2.5}  # [ASSUMED] coach 3 front bogie
      - {type: side, centre_m: 93.18, wheelbase_m: 2.5}  # [ASSUMED] coach 3 rear bogie
      - {type: side, centre_m: 100.58, wheelbase_m: 2.5}  # [ASSUMED] coach 4 front bogie
      - {type: side, centre_m: 119.58, wheelbase_m: 2.5}  # [ASSUMED] coach 4 rear bogie
      - {type: side, centre_m: 126.98, wheelbase_m: 2.5}  # [ASSUMED] coach 5 front bogie
      - {type: side, centre_m: 145.98, wheelbase_m: 2.5}  # [ASSUMED] coach 5 rear bogie
      - {type: side, centre_m: 153.38, wheelbase_m: 2.5}  # [ASSUMED] coach 6 front bogie
      - {type: side, centre_m: 172.38, wheelbase_m: 2.5}  # [ASSUMED] coach 6 rear bogie
      - {type: traction, centre_m: 180.8, wheelbase_m: 3.0}  # [ASSUMED] T2 front bogie
      - {type: traction, centre_m: 192.26, wheelbase_m: 3.0}  # [ASSUMED] T2 rear bogie
  freight:
    description: Freight train of 6 loaded four-axle bogie wagons (no locomotive, as Table 7-8)
    sources:
      - thesis Table 7-5 (after [54]); Table 7-8 (4638 kN, 24 axles)
    # Table 7-8 check: 6 x (70000 + 2 x 1600 + 4 x 1400) = 472800 kg = 4638.2 kN.
    # ASSUMPTION (no layout printed): the typical wagon of docs/train_and_rail.md, 17.0 m over
    # buffers, bogie centres 14.0 m, wheelbase 1.8 m (Y25-type bogie), bogies
    # symmetric in the wagon.
    first_axle_from_front_m: 0.6  # ASSUMPTION: (17.0 - 14.0)/2 - 0.9
    car_types:
      wagon: {car_body_mass_kg: 70000.0, bogie_mass_kg: 1600.0, wheelset_mass_kg: 1400.0,
             k1_n_m_per_wheelset: 22800000.0, c1_n_s_m_per_wheelset: 2330.0,
             k2_n_m_per_bogie: 4000000.0, c2_n_s_m_per_bogie: 60000.0}
    # train length 102.0 m
    bodies:
      - {type: wagon, length_m: 17.0, bogies: [0, 1]}  # wagon 1, -0.6 .. 16.4 m
      - {type: wagon, length_m: 17.0, bogies: [2, 3]}  # wagon 2, 16.4 .. 33.4 m
      - {type: wagon, length_m: 17.0, bogies: [4, 5]}  # wagon 3, 33.4 .. 50.4 m
      - {type: wagon, length_m: 17.0, bogies: [6, 7]}  # wagon 4, 50.4 .. 67.4 m
      - {type: wagon, length_m: 17.0, bogies: [8, 9]}  # wagon 5, 67.4 .. 84.4 m
      - {type: wagon, length_m: 17.0, bogies: [10, 11]}  # wagon 6, 84.4 .. 101.4 m
    bogies:
      - {type: wagon, centre_m: 0.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 1 front bogie
      - {type: wagon, centre_m: 14.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 1 rear bogie
      - {type: wagon, centre_m: 17.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 2 front bogie
      - {type: wagon, centre_m: 31.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 2 rear bogie
      - {type: wagon, centre_m: 34.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 3 front bogie
      - {type: wagon, centre_m: 48.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 3 rear bogie
      - {type: wagon, centre_m: 51.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 4 front bogie
      - {type: wagon, centre_m: 65.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 4 rear bogie
      - {type: wagon, centre_m: 68.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 5 front bogie
      - {type: wagon, centre_m: 82.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 5 rear bogie
      - {type: wagon, centre_m: 85.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 6 front bogie
      - {type: wagon, centre_m: 99.9, wheelbase_m: 1.8}  # [ASSUMED] wagon 6 rear bogie
  tram:
    description: Bombardier T2000 low-floor tram (Brussels), 3 modules, 6 axles, UIC (A1)+Bo'+(1A)
    sources:
      - thesis Table 7-7 (after Kouroussis et al. [45]); Table 7-8 (271 kN, 6 axles)
      - axle arrangement (A1)+Bo'+(1A) and length 22.8 m of the Brussels T2000
    # Reading of Table 7-7 (ASSUMPTION): each end module rests on one bogie with a
    # motored wheelset ("front and rear cars" row, 1025 kg) at the outer end and a
    # pair of independent trailer wheels ("trailer wheels" row, 160 kg, k1 = 5.88
    # MN/m) at the inner end; the central module rests on a two-motor Bo' bogie
    # ("central car" row). Each module's whole weight goes to its own bogie
    # (articulations carry no vertical load). Table 7-8 check: 2 x 7580 + 2600 +
    # 3 x 1800 + 4 x 1025 + 2 x 160 = 27580 kg = 270.6 kN (thesis 271 kN).
    # NOTE: k2 = 960 MN/m is printed in Table 7-7 and kept; it may be a unit slip
    # for 0.96 MN/m (which would give a 1.8 Hz body bounce). With 960 MN/m the body
    # rides on the primary springs alone (15.4 Hz on the motor wheelsets, 5.6 Hz on
    # the trailer wheels, both damped about 2 %), and at 100 km/h over class 3 the
    # wheels hop: measured on the default model, mean vertical PPV 5.24 mm/s, the
    # highest of the five trains (0.96 MN/m: 1.57 mm/s, the lowest; README "Train
    # types", benchmarks/train_loads.py).
    # ASSUMPTION (geometry, not printed): modules 8.65 + 5.5 + 8.65 m = 22.8 m,
    # end bogie centres 2.8 m from the tram ends, central bogie at the central
    # module centre, wheelbase 1.8 m.
    first_axle_from_front_m: 1.9  # ASSUMPTION: 2.8 - 0.9
    car_types:
      front_rear: {car_body_mass_kg: 7580.0, bogie_mass_kg: 1800.0, wheelset_mass_kg: 1025.0,
                  k1_n_m_per_wheelset: 44000000.0, c1_n_s_m_per_wheelset: 18000.0,
                  k2_n_m_per_bogie: 960000000.0, c2_n_s_m_per_bogie: 56250.0}  # 'front and rear cars'
      trailer_wheels: {car_body_mass_kg: 7580.0, bogie_mass_kg: 1800.0, wheelset_mass_kg: 160.0,
                      k1_n_m_per_wheelset: 5880000.0, c1_n_s_m_per_wheelset: 6000.0,
                      k2_n_m_per_bogie: 960000000.0, c2_n_s_m_per_bogie: 56250.0}  # independent wheels of the end bogies
      central: {car_body_mass_kg: 2600.0, bogie_mass_kg: 1800.0, wheelset_mass_kg: 1025.0,
               k1_n_m_per_wheelset: 44000000.0, c1_n_s_m_per_wheelset: 18000.0,
               k2_n_m_per_bogie: 960000000.0, c2_n_s_m_per_bogie: 56250.0}  # 'central car'
    # train length 22.8 m
    bodies:
      - {type: front_rear, length_m: 8.65, bogies: [0]}  # front module, -1.9 .. 6.75 m, all on bogie 0
      - {type: central, length_m: 5.5, bogies: [1]}  # central module, 6.75 .. 12.25 m, all on bogie 1
      - {type: front_rear, length_m: 8.65, bogies: [2]}  # rear module, 12.25 .. 20.9 m, all on bogie 2
    bogies:
      - {type: front_rear, centre_m: 0.9, wheelbase_m: 1.8, axle_types: [front_rear, trailer_wheels]}  # [ASSUMED] front (A1) bogie: motored axle leading
      - {type: central, centre_m: 9.5, wheelbase_m: 1.8}  # [ASSUMED] central Bo' bogie (11.4 m from the front)
      - {type: front_rear, centre_m: 18.1, wheelbase_m: 1.8, axle_types: [trailer_wheels, front_rear]}  # [ASSUMED] rear (1A) bogie: motored axle trailing
