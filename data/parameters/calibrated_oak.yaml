# Written by headopt calibrate; see 'generated' for how and from what.
name: calibrated_oak
description: Calibrated strengths of the roller/trunk contact and cutting coefficients with their distributions
  (headopt calibrate).
generated:
  by: headopt calibrate data/experiments --out reports/calibration --seed 20261213 --bootstrap 1000 --name
    calibrated_oak
  seed: 20261213
  note: 'Fitted by headopt.calibration from the records in data/experiments. Its input records are GENERATED
    stand-ins (data/experiments/generate_campaign.py), not measurements: these values show the pipeline
    at work and reproduce the paper''s means by construction. 131 record(s) excluded by rules (excluded_records.csv).
    The k covariance is the least-squares estimation covariance of the pooled fit (uncertainty of the
    mean k''s), not a branch-to-branch spread.'
  inputs:
  - data/experiments/gripping_tests.csv
  - data/experiments/feeding_tests.csv
  - data/experiments/cutting_curves.csv
  - data/experiments/knives.csv
  generated_inputs:
  - data/experiments/gripping_tests.csv
  - data/experiments/feeding_tests.csv
  - data/experiments/cutting_curves.csv
  - data/experiments/knives.csv
citations:
  calibration: Fitted by headopt calibrate from data/experiments (GENERATED stand-in records).
  paper_reference: Modelling and simulation of an harvester head mechanism (ECOMEF), Table 2 context;
    reference moisture assumed in data/parameters/paper_reference.yaml.
  wood_handbook: Kretschmann (2010), Wood Handbook FPL-GTR-190, Table 5-13 and Eq. 5-3.
parameters:
  stress_perpendicular:
    value: 2.2117e+07 Pa
    unit: Pa
    citation: calibration
    description: fitted mean sigma_perp
  stress_parallel:
    value: 2.41646e+07 Pa
    unit: Pa
    citation: calibration
    description: fitted mean sigma_par
  cutting_coefficient_x:
    value: 7.75742e+06 Pa
    unit: Pa
    citation: calibration
    description: k_Sx at T_ref
  cutting_coefficient_z:
    value: 1.82072e+08 Pa
    unit: Pa
    citation: calibration
    description: k_Sz at T_ref
  cutting_coefficient_edge:
    value: 85404.6 N/m
    unit: N/m
    citation: calibration
    description: k_L at T_ref
  reference_moisture_ratio:
    value: 0.8
    unit: '1'
    citation: paper_reference
    description: T_ref at which the k's hold
  fibre_saturation_moisture:
    value: 0.25
    unit: '1'
    citation: wood_handbook
    description: Mp of the moisture law (white oak)
  dry_to_green_ratio:
    value: 2.094139030570622
    unit: '1'
    citation: calibration
    description: fitted R = k(12 %) / k(green)
extra:
  distributions:
    stress_perpendicular:
      family: norm
      parameters:
        loc: 22116983.42389139
        scale: 6295565.809143285
      unit: Pa
      aic: 9838.793710875354
      ks_pvalue: 0.7353372055927838
      ad_statistic: 0.4310268670598134
      n: 288
      mean: 22116983.42389139
      std: 6295565.809143285
      ci95:
        loc:
        - 21400871.343039922
        - 22852594.99719953
        scale:
        - 5786365.501078259
        - 6771168.053863567
        mean:
        - 21400871.343039922
        - 22852594.99719953
        std:
        - 5786365.501078259
        - 6771168.053863567
      bootstrap:
        samples: 1000
        seed: 2517187604
        method: percentile
      candidates:
        norm:
          aic: 9838.793710875354
          ks_pvalue: 0.7353372055927838
          ad_statistic: 0.4310268670598134
        weibull_min:
          aic: 9839.839098918557
          ks_pvalue: 0.41648919350624924
          ad_statistic: 0.7101472485924205
        gamma:
          aic: 9854.097556527786
          ks_pvalue: 0.08046715518787761
          ad_statistic: 1.5150714209169678
        lognorm:
          aic: 9877.427035746121
          ks_pvalue: 0.009246734358680559
          ad_statistic: 3.1563621409773077
    stress_parallel:
      family: norm
      parameters:
        loc: 24164559.645991787
        scale: 4513044.620101964
      unit: Pa
      aic: 9647.058553012861
      ks_pvalue: 0.9861066384825236
      ad_statistic: 0.17696952112214603
      n: 288
      mean: 24164559.645991787
      std: 4513044.620101964
      ci95:
        loc:
        - 23642821.862849947
        - 24700163.56195517
        scale:
        - 4137687.5341933784
        - 4850958.365514048
        mean:
        - 23642821.862849947
        - 24700163.56195517
        std:
        - 4137687.5341933784
        - 4850958.365514048
      bootstrap:
        samples: 1000
        seed: 1944307185
        method: percentile
      candidates:
        norm:
          aic: 9647.058553012861
          ks_pvalue: 0.9861066384825236
          ad_statistic: 0.17696952112214603
        gamma:
          aic: 9653.483616247122
          ks_pvalue: 0.6825509528133553
          ad_statistic: 0.5850987139796757
        weibull_min:
          aic: 9656.688800890603
          ks_pvalue: 0.47831414514786774
          ad_statistic: 0.8766710600503984
        lognorm:
          aic: 9662.324725434219
          ks_pvalue: 0.35716402835079697
          ad_statistic: 1.156390784084067
  cutting_coefficients:
    names:
    - cutting_coefficient_x
    - cutting_coefficient_z
    - cutting_coefficient_edge
    mean:
    - 7757423.293727927
    - 182072380.76646975
    - 85404.6302060095
    covariance:
    - - 7808945.970950456
      - -38894943.85131033
      - 37771.718650730785
    - - -38894943.85131026
      - 1439251544.82287
      - -7882085.121497941
    - - 37771.718650730865
      - -7882085.121497941
      - 51921.85056287242
    units:
    - Pa
    - Pa
    - N/m
    n_points: 2560
    residual_std: 95.64925331485384
    r_squared: 0.9999852643946213
    moisture_model:
      kind: wood_handbook_eq_5_3
      law: headopt.laws.delimbing.cutting_coefficients
      formula: k(T_H) = k_ref * f(T_H) / f(T_ref), f(M) = R ** ((Mp - min(M, Mp)) / (Mp - 0.12))
      reference_moisture_ratio: 0.8
      fibre_saturation_moisture: 0.25
      dry_to_green_ratio: 2.094139030570622
      dry_to_green_ratio_se: 0.00035508148873679684
      joint_covariance_with_ratio:
      - - 7808945.970950456
        - -38894943.85131033
        - 37771.718650730785
        - -0.07269686528239369
      - - -38894943.85131026
        - 1439251544.82287
        - -7882085.121497941
        - 0.5894343762194211
      - - 37771.718650730865
        - -7882085.121497941
        - 51921.85056287242
        - -0.011894338174040998
      - - -0.07269686528239368
        - 0.5894343762194209
        - -0.011894338174040998
        - 1.2608286364353996e-07
  moisture_ratio:
    family: weibull_min
    parameters:
      c: 2.5586465624684167
      scale: 0.614752031041741
    unit: '1'
    aic: -3.59158793127766
    ks_pvalue: 0.8241721250268543
    ad_statistic: 0.6980452171419245
    n: 64
    mean: 0.545777885566777
    std: 0.22874452210062515
    ci95:
      c:
      - 2.1751461758336523
      - 3.1053169074842453
      scale:
      - 0.5514988928534872
      - 0.672228267173747
      mean:
      - 0.4885339162383011
      - 0.598747510361712
      std:
      - 0.20108762753986154
      - 0.25420765734591333
    bootstrap:
      samples: 1000
      seed: 1051862449
      method: percentile
    candidates:
      weibull_min:
        aic: -3.59158793127766
        ks_pvalue: 0.8241721250268543
        ad_statistic: 0.6980452171419245
      norm:
        aic: -0.42271652317021324
        ks_pvalue: 0.8659773383917824
        ad_statistic: 0.7132418770630409
      gamma:
        aic: 0.7885908850342194
        ks_pvalue: 0.7086296566650407
        ad_statistic: 0.9397358286225881
      lognorm:
        aic: 6.396707033771983
        ks_pvalue: 0.4342180760478813
        ad_statistic: 1.3578831974348162
    note: distribution of the branch moisture ratios of the cutting campaign
  excluded_records: 131
