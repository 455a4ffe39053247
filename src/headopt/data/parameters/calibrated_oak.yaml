# Written by headopt calibrate; see 'generated' for how and from what.
name: calibrated_oak
description: Calibrated strengths of the roller/trunk contact and cutting coefficients with their distributions
  (headopt calibrate).
generated:
  by: headopt calibrate src/headopt/data/experiments --out reports/calibration --seed 20261213 --bootstrap 1000 --name
    calibrated_oak
  seed: 20261213
  note: 'Fitted by headopt.calibration from the records in src/headopt/data/experiments. Its input records are GENERATED
    stand-ins (scripts/generate_campaign.py), not measurements: these values show the pipeline
    at work and reproduce the paper''s means by construction (the k''s within their stated mean_uncertainty:
    the generated branches spread). 131 record(s) excluded by rules (excluded_records.csv). Each quantity
    carries its population spread (test-to-test, branch-to-branch: what a Monte Carlo samples) and, separately,
    the uncertainty of its mean (mean_uncertainty; for the k''s a jackknife over the curves).'
  inputs:
  - src/headopt/data/experiments/gripping_tests.csv
  - src/headopt/data/experiments/feeding_tests.csv
  - src/headopt/data/experiments/cutting_curves.csv
  - src/headopt/data/experiments/knives.csv
  generated_inputs:
  - src/headopt/data/experiments/gripping_tests.csv
  - src/headopt/data/experiments/feeding_tests.csv
  - src/headopt/data/experiments/cutting_curves.csv
  - src/headopt/data/experiments/knives.csv
citations:
  calibration: Fitted by headopt calibrate from src/headopt/data/experiments (GENERATED stand-in records).
  paper_reference: Modelling and simulation of an harvester head mechanism (ECOMEF), Table 2 context;
    reference moisture assumed in src/headopt/data/parameters/paper_reference.yaml.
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
    value: 7.70132e+06 Pa
    unit: Pa
    citation: calibration
    description: k_Sx at T_ref
  cutting_coefficient_z:
    value: 1.81161e+08 Pa
    unit: Pa
    citation: calibration
    description: k_Sz at T_ref
  cutting_coefficient_edge:
    value: 84737.3 N/m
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
    value: 2.118062534691064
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
        - 21400871.34303992
        - 22852594.99719953
        scale:
        - 5786365.501078258
        - 6771168.053863566
        mean:
        - 21400871.34303992
        - 22852594.99719953
        std:
        - 5786365.501078258
        - 6771168.053863566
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
          ad_statistic: 0.7101472485923637
        gamma:
          aic: 9854.097556527786
          ks_pvalue: 0.08046715518787595
          ad_statistic: 1.5150714209169678
        lognorm:
          aic: 9877.427035746121
          ks_pvalue: 0.009246734358680215
          ad_statistic: 3.1563621409773646
      spread: 'population: the test-to-test distribution above (family, parameters) is what a Monte Carlo
        samples by default'
      mean_uncertainty:
        se: 363706.4053117636
        ci95:
        - 21400871.34303992
        - 22852594.99719953
        unit: Pa
        method: percentile bootstrap of the mean over the sample (1000 resamples, seed 2517187604); se
          = sd of the bootstrap means
    stress_parallel:
      family: norm
      parameters:
        loc: 24164559.645991784
        scale: 4513044.620101963
      unit: Pa
      aic: 9647.058553012861
      ks_pvalue: 0.9861066384825254
      ad_statistic: 0.17696952112214603
      n: 288
      mean: 24164559.645991784
      std: 4513044.620101963
      ci95:
        loc:
        - 23642821.86284994
        - 24700163.56195516
        scale:
        - 4137687.5341933775
        - 4850958.365514048
        mean:
        - 23642821.86284994
        - 24700163.56195516
        std:
        - 4137687.5341933775
        - 4850958.365514048
      bootstrap:
        samples: 1000
        seed: 1944307185
        method: percentile
      candidates:
        norm:
          aic: 9647.058553012861
          ks_pvalue: 0.9861066384825254
          ad_statistic: 0.17696952112214603
        gamma:
          aic: 9653.483616247122
          ks_pvalue: 0.6825509528133711
          ad_statistic: 0.5850987139796757
        weibull_min:
          aic: 9656.688800890603
          ks_pvalue: 0.47831414514786774
          ad_statistic: 0.8766710600503984
        lognorm:
          aic: 9662.324725434217
          ks_pvalue: 0.3571640283508115
          ad_statistic: 1.156390784084067
      spread: 'population: the test-to-test distribution above (family, parameters) is what a Monte Carlo
        samples by default'
      mean_uncertainty:
        se: 265162.2985274017
        ci95:
        - 23642821.86284994
        - 24700163.56195516
        unit: Pa
        method: percentile bootstrap of the mean over the sample (1000 resamples, seed 1944307185); se
          = sd of the bootstrap means
  cutting_coefficients:
    names:
    - cutting_coefficient_x
    - cutting_coefficient_z
    - cutting_coefficient_edge
    units:
    - Pa
    - Pa
    - N/m
    covariance_units:
    - - Pa^2
      - Pa^2
      - Pa*N/m
    - - Pa^2
      - Pa^2
      - Pa*N/m
    - - Pa*N/m
      - Pa*N/m
      - N/m^2
    mean:
    - 7701324.097524373
    - 181161323.41177028
    - 84737.31860510305
    population_spread:
      meaning: 'branch-to-branch (curve-to-curve) distribution of the k''s at T_ref: what a Monte Carlo
        over branches samples (the default of headopt.uq.load_calibrated_inputs)'
      family: joint_normal
      covariance:
      - - 1320777530899.7095
        - -1069260207445.54
        - -1647730850.6888096
      - - -1069260207445.54
        - 925583913610689.8
        - 34046809402.82412
      - - -1647730850.6888096
        - 34046809402.82412
        - 150886217.14459333
      sd:
      - 1149250.8563841532
      - 30423410.617659055
      - 12283.575096224768
      coefficient_of_variation:
      - 0.14922769667018498
      - 0.16793546240832113
      - 0.14496063007928395
      correlation:
      - - 1.0
        - -0.030581632828858913
        - -0.11672036899050213
      - - -0.030581632828858913
        - 1.0
        - 0.09110531943955441
      - - -0.11672036899050213
        - 0.09110531943955441
        - 1.0
      sd_ci95:
      - - 977736.7512614622
        - 1393305.903038052
      - - 25912675.019808594
        - 36848699.20709858
      - - 10362.38045982641
        - 14996.342793640259
      n_curves: 64
      method: 'two-stage fit: each curve alone (least squares), scaled to T_ref by the fitted moisture
        law; covariance = sample covariance of the per-curve k''s minus their mean estimation covariance
        (method of moments, made positive semi-definite); sd interval: chi-square with n_curves - 1 dof
        (normal spread), shifted by the same estimation variance'
    mean_uncertainty:
      meaning: 'uncertainty of the estimated mean k''s (NOT a spread of branches): for statements about
        the mean; sampled by headopt.uq only with uncertainty=''mean_uncertainty'''
      covariance:
      - - 21813776122.52661
        - 21771429929.60465
        - -9423082.71959621
      - - 21771429929.60465
        - 15727811797976.365
        - 1034845356.6229674
      - - -9423082.71959621
        - 1034845356.6229674
        - 2691229.6725492505
      se:
      - 147694.87507197604
      - 3965830.5306677395
      - 1640.4967761471678
      ci95:
      - - 7406179.440745507
        - 7996468.754303238
      - - 173236243.47757038
        - 189086403.34597018
      - - 81459.0473874536
        - 88015.5898227525
      dof: 63
      method: mean of the per-curve k's at T_ref (two-stage fit, the curve as the independent unit); covariance
        by the leave-one-curve-out jackknife over the 64 curves, the fitted moisture ratio R included;
        t intervals with 63 dof
    n_points: 2560
    within_curve_residual_std: 95.56597481224584
    diagnostics:
      point_independent_mean:
      - 8480846.31912377
      - 200432862.88563737
      - -20312.372362723167
      point_independent_se:
      - 181782.6542519204
      - 2462220.622064408
      - 14782.910572229977
      pooled_residual_std: 6128.343526541194
      note: 'the former route, NOT an estimate to use: one least-squares fit over all curve points with
        s^2 (J^T J)^-1 standard errors, as if every point were independent. It weights a curve by the
        size of its branch, so a few large branches'' own k''s carry it (and leak between the nearly collinear
        regressors), and its standard errors ignore that the points of one curve share their branch; shown
        only for comparison with mean and mean_uncertainty'
    moisture_model:
      kind: wood_handbook_eq_5_3
      law: headopt.laws.delimbing.cutting_coefficients
      formula: k(T_H) = k_ref * f(T_H) / f(T_ref), f(M) = R ** ((Mp - min(M, Mp)) / (Mp - 0.12))
      reference_moisture_ratio: 0.8
      fibre_saturation_moisture: 0.25
      dry_to_green_ratio: 2.118062534691064
      dry_to_green_ratio_se: 0.09043021006074665
      dry_to_green_ratio_se_method: leave-one-curve-out jackknife
      mean_uncertainty_with_ratio:
      - - 21813776122.52661
        - 21771429929.60465
        - -9423082.71959621
        - -2969.4369485392413
      - - 21771429929.60465
        - 15727811797976.365
        - 1034845356.6229674
        - -146039.7461722414
      - - -9423082.71959621
        - 1034845356.6229674
        - 2691229.6725492505
        - -52.573068759070466
      - - -2969.4369485392413
        - -146039.7461722414
        - -52.573068759070466
        - 0.008177622891630765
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
    spread: 'population: the test-to-test distribution above (family, parameters) is what a Monte Carlo
      samples by default'
    mean_uncertainty:
      se: 0.02856522193851861
      ci95:
      - 0.4885339162383011
      - 0.598747510361712
      unit: '1'
      method: percentile bootstrap of the mean over the sample (1000 resamples, seed 1051862449); se =
        sd of the bootstrap means
    note: distribution of the branch moisture ratios of the cutting campaign
  excluded_records: 131
