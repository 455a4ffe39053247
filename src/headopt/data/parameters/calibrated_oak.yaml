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
    value: 7.70704e+06 Pa
    unit: Pa
    citation: calibration
    description: k_Sx at T_ref
  cutting_coefficient_z:
    value: 1.81267e+08 Pa
    unit: Pa
    citation: calibration
    description: k_Sz at T_ref
  cutting_coefficient_edge:
    value: 84781.4 N/m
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
    value: 2.095211438776369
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
    - 7707039.52309651
    - 181267158.36442167
    - 84781.38110394603
    population_spread:
      meaning: 'branch-to-branch (curve-to-curve) distribution of the k''s at T_ref: what a Monte Carlo
        over branches samples (the default of headopt.uq.load_calibrated_inputs)'
      family: joint_normal
      covariance:
      - - 1322256490533.5977
        - -1129816738090.8916
        - -1691112521.5938623
      - - -1129816738090.8916
        - 924636986093418.6
        - 34681305440.833
      - - -1691112521.5938623
        - 34681305440.833
        - 148010024.25672832
      sd:
      - 1149894.1214449257
      - 30407844.15399123
      - 12165.937048034086
      coefficient_of_variation:
      - 0.14920049624747803
      - 0.16775153551455216
      - 0.14349774549105382
      correlation:
      - - 1.0
        - -0.03231205057721562
        - -0.12088407358878989
      - - -0.03231205057721562
        - 1.0
        - 0.09374848124619807
      - - -0.12088407358878989
        - 0.09374848124619807
        - 1.0
      sd_ci95:
      - - 979241.687090867
        - 1394496.1798156807
      - - 25897050.73263983
        - 36828275.56804163
      - - 10287.162650969376
        - 14947.806492478943
      n_curves: 64
      n_branches: 64
      method: 'random-effects meta-analysis of the per-curve k''s (each curve alone by least squares,
        its estimation covariance from the campaign''s noise model a + b F^2 fitted to all residuals),
        in units of each k''s median, curves of one branch combined: each variance by REML of that k alone
        (never above the observed scatter), each correlation by REML of the pair, made positive semi-definite;
        sd interval: Q-profile (generalised Q statistic, chi-square with n_branches - 1 dof)'
    mean_uncertainty:
      meaning: 'uncertainty of the estimated mean k''s (NOT a spread of branches): for statements about
        the mean; sampled by headopt.uq only with uncertainty=''mean_uncertainty'''
      covariance:
      - - 21820677424.15715
        - 18449596164.943787
        - -10632676.07856186
      - - 18449596164.943787
        - 15600590345137.594
        - 996458200.3920937
      - - -10632676.07856186
        - 996458200.3920937
        - 2642211.8946769773
      se:
      - 147718.236599809
      - 3949758.264139414
      - 1625.4882019494873
      ci95:
      - - 7411848.182029441
        - 8002230.864163579
      - - 173374196.29203552
        - 189160120.4368078
      - - 81533.10212860123
        - 88029.66007929083
      dof: 63
      method: 'generalised least squares mean of the per-curve k''s at T_ref (weights: the spread plus
        each curve''s estimation covariance), the moisture ratio R from the same estimating equations;
        covariance by the leave-one-branch-out jackknife over the 64 branches (64 curves), R included;
        t intervals with 63 dof'
    warnings:
    - 'curve C028: its residual variance is 1.9 times the campaign''s noise model; its own noise level
      is used'
    - 'curve C062: its residual variance is 1.95 times the campaign''s noise model; its own noise level
      is used'
    n_points: 2560
    within_curve_residual_std: 95.56597481224598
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
      dry_to_green_ratio: 2.095211438776369
      dry_to_green_ratio_se: 0.09352173510861606
      dry_to_green_ratio_se_method: leave-one-branch-out jackknife
      mean_uncertainty_with_ratio:
      - - 21820677424.15715
        - 18449596164.943787
        - -10632676.07856186
        - -2978.0015362607464
      - - 18449596164.943787
        - 15600590345137.594
        - 996458200.3920937
        - -130118.61658581335
      - - -10632676.07856186
        - 996458200.3920937
        - 2642211.8946769773
        - -49.91529476981391
      - - -2978.0015362607464
        - -130118.61658581335
        - -49.91529476981391
        - 0.008746314937726148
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
