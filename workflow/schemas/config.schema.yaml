$schema: "https://json-schema.org/draft/2020-12/schema"
description: tooltransfer configuration (see config/config.yaml for what each key means)
type: object
additionalProperties: false
$defs:
  posint: {type: integer, minimum: 1}
  # tool, behavior, object, modality and context are filled in from the package's one list of
  # the dataset's names (tooltransfer.vocabulary.SCHEMA_DEFS) when the workflow loads this file.
  context: {type: string}
  tool: {type: string}
  behavior: {type: string}
  object: {type: string}
  modality: {type: string}
  feature_params:
    type: object
    additionalProperties: false
    properties:
      audio_sample_rate: {$ref: "#/$defs/posint"}
      n_fft: {$ref: "#/$defs/posint"}
      hop_length: {$ref: "#/$defs/posint"}
      n_mels: {$ref: "#/$defs/posint"}
      time_bins: {$ref: "#/$defs/posint"}
      freq_bins: {$ref: "#/$defs/posint"}
required: [arithmetic, dataset, simulation, contexts, features, protocol, tasks, methods, classifiers,
           fusion, settings, tl, kema, mlp, svm, knn, dt, rf, ab, gn, tables, curve,
           multi_source, recognition, figures, resources, bench]
properties:
  arithmetic: {enum: [reproducible, fast]}
  dataset:
    type: object
    additionalProperties: false
    required: [source, path, url, sha256, format, min_length_fraction, max_length_factor, max_unpacked_bytes, max_unpacked_members, max_unpacked_ratio,
               download_deadline_s]
    properties:
      source: {enum: [simulated, raw, features, download]}
      path: {type: [string, "null"]}
      url: {type: [string, "null"]}
      sha256:
        anyOf:
          - {type: "null"}
          - {type: string, pattern: "^[0-9a-fA-F]{64}$"}
      format: {enum: [raw, features]}
      min_length_fraction: {type: number, minimum: 0, maximum: 1}
      max_length_factor: {type: number, minimum: 1}
      max_unpacked_bytes: {type: integer, minimum: 1}
      max_unpacked_members: {type: integer, minimum: 1}
      max_unpacked_ratio: {type: number, exclusiveMinimum: 0}
      download_deadline_s: {type: number, exclusiveMinimum: 0}
    allOf:
      - if: {properties: {source: {enum: [raw, features]}}}
        then: {properties: {path: {type: string, minLength: 1}}}
      - if: {properties: {source: {const: download}}}
        then:
          properties:
            url: {type: string, minLength: 1}
            sha256: {type: string}
  simulation:
    type: object
    additionalProperties: false
    required: [seed, length_scale, trials, behaviors]
    properties:
      seed: {type: integer, minimum: 0}
      length_scale: {type: number, exclusiveMinimum: 0, maximum: 4}
      trials: {type: integer, minimum: 2, maximum: 10}
      behaviors:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/behavior"}
  contexts:
    type: object
    additionalProperties: false
    required: [tools, behaviors, modalities, objects]
    properties:
      tools: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/tool"}}
      behaviors: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/behavior"}}
      modalities: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/modality"}}
      objects:
        anyOf:
          - {type: "null"}
          - {type: array, minItems: 3, uniqueItems: true, items: {$ref: "#/$defs/object"}}
  features:
    type: object
    additionalProperties: false
    required: [audio_sample_rate, n_fft, hop_length, n_mels, time_bins, freq_bins, overrides]
    properties:
      audio_sample_rate: {$ref: "#/$defs/posint"}
      n_fft: {$ref: "#/$defs/posint"}
      hop_length: {$ref: "#/$defs/posint"}
      n_mels: {$ref: "#/$defs/posint"}
      time_bins: {$ref: "#/$defs/posint"}
      freq_bins: {$ref: "#/$defs/posint"}
      overrides:
        type: object
        propertyNames: {$ref: "#/$defs/context"}
        additionalProperties: {$ref: "#/$defs/feature_params"}
  protocol:
    type: object
    additionalProperties: false
    required: [variant, repeats, seed, shared_objects, object_splits, folds, trial_fold, augment_trials,
               augment_ddof, augment_source, transfer_rows, augment_baselines, augment_transfer]
    properties:
      variant: {enum: [released, equalized]}
      repeats: {$ref: "#/$defs/posint"}
      seed: {type: integer, minimum: 0}
      shared_objects: {$ref: "#/$defs/posint"}
      object_splits: {enum: [released, seeded, null]}
      folds: {type: integer, minimum: 2}
      trial_fold: {enum: [per_repeat, per_modality, null]}
      augment_trials: {type: integer, minimum: 0}
      augment_ddof: {enum: [0, 1]}
      augment_source: {enum: [novel, all, null]}
      transfer_rows: {enum: [alignment, train_trials, null]}
      augment_baselines: {type: [boolean, "null"]}
      augment_transfer: {type: [boolean, "null"]}
  tasks:
    type: array
    minItems: 1
    uniqueItems: true
    items: {enum: [cross_tool, cross_behavior, all_pairs, multi_source]}
  methods:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: string, pattern: "^[a-z][a-z0-9_]*$"}
  plugins:
    type: object
    additionalProperties: {type: string, pattern: "^.+:[A-Za-z_][A-Za-z0-9_]*$"}
  method_params:
    type: object
    additionalProperties: {type: object}
  classifiers:
    type: array
    minItems: 1
    uniqueItems: true
    items: {enum: [mlp, svm, svm-lin, knn, dt, rf, ab, gn]}
  fusion:
    type: array
    minItems: 1
    uniqueItems: true
    items: {enum: [train_accuracy, uniform, test_accuracy]}
    contains: {const: train_accuracy}
  settings:
    type: array
    minItems: 1
    uniqueItems: true
    items: {enum: [aug, noaug]}
  tl:
    type: object
    additionalProperties: false
    required: [hidden, latent_dim, margin, lr, epochs, batch_size, redraw_each_epoch, pair_draw,
               per_context, standardize, device, precision, update, early_exit, log_every]
    properties:
      hidden: {type: array, minItems: 1, items: {$ref: "#/$defs/posint"}}
      latent_dim: {$ref: "#/$defs/posint"}
      margin: {type: number, minimum: 0}
      lr: {type: number, exclusiveMinimum: 0}
      epochs: {$ref: "#/$defs/posint"}
      batch_size: {$ref: "#/$defs/posint"}
      redraw_each_epoch: {type: boolean}
      pair_draw: {enum: [rows, contexts]}
      per_context: {type: boolean}
      standardize: {enum: [pooled, per_context, none]}
      device: {enum: [auto, cpu, cuda]}
      precision: {enum: [auto, fp32, bf16]}
      update: {enum: [auto, eager, compiled]}
      early_exit: {enum: [exact, never]}
      log_every: {$ref: "#/$defs/posint"}
  kema:
    type: object
    additionalProperties: false
    required: [sigma_scale, k, mu, n_components, sigma_mean, variants]
    properties:
      sigma_scale: {type: number, exclusiveMinimum: 0}
      k: {$ref: "#/$defs/posint"}
      mu: {type: number, minimum: 0, maximum: 1}
      n_components: {$ref: "#/$defs/posint"}
      sigma_mean: {enum: [pairs, matrix, null]}
      variants:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [faithful, aligned]}
  mlp:
    type: object
    additionalProperties: false
    required: [hidden, lr, epochs, batch_size, standardize]
    properties:
      hidden: {$ref: "#/$defs/posint"}
      lr: {type: number, exclusiveMinimum: 0}
      epochs: {$ref: "#/$defs/posint"}
      batch_size: {$ref: "#/$defs/posint"}
      standardize: {type: [boolean, "null"]}
  svm:
    type: object
    additionalProperties: false
    required: [C, standardize, train_accuracy]
    properties:
      C: {type: number, exclusiveMinimum: 0}
      standardize: {type: [boolean, "null"]}
      train_accuracy: {enum: [proba, predict, null]}
  tables:
    type: object
    additionalProperties: false
    required: [std_ddof, chance_alpha]
    properties:
      std_ddof: {enum: [0, 1, null]}
      chance_alpha: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
  knn:
    type: object
    additionalProperties: false
    required: [n_neighbors]
    properties:
      n_neighbors: {$ref: "#/$defs/posint"}
  dt:
    type: object
    additionalProperties: false
    required: [max_depth]
    properties:
      max_depth: {anyOf: [{type: "null"}, {$ref: "#/$defs/posint"}]}
  rf:
    type: object
    additionalProperties: false
    required: [n_estimators, max_depth]
    properties:
      n_estimators: {$ref: "#/$defs/posint"}
      max_depth: {anyOf: [{type: "null"}, {$ref: "#/$defs/posint"}]}
  ab:
    type: object
    additionalProperties: false
    required: [n_estimators, learning_rate]
    properties:
      n_estimators: {$ref: "#/$defs/posint"}
      learning_rate: {type: number, exclusiveMinimum: 0}
  gn:
    type: object
    additionalProperties: false
    required: [var_smoothing]
    properties:
      var_smoothing: {type: number, minimum: 0}
  curve:
    type: object
    additionalProperties: false
    required: [projections, counts, setting, classifier]
    properties:
      projections:
        type: [array, "null"]
        minItems: 1
        items:
          anyOf:
            - {enum: [cross_tool, cross_behavior]}
            - {type: array, minItems: 2, maxItems: 2, items: {$ref: "#/$defs/context"}}
      counts: {type: [array, "null"], minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/posint"}}
      setting: {enum: [aug, noaug]}
      classifier: {enum: [mlp, svm, svm-lin, knn, dt, rf, ab, gn]}
  multi_source:
    type: object
    additionalProperties: false
    required: [groups, targets, settings, classifier]
    properties:
      groups:
        type: array
        minItems: 1
        items:
          anyOf:
            - {enum: [same_tool, same_behavior]}
            - type: object
              additionalProperties: false
              required: [target, sources]
              properties:
                target: {$ref: "#/$defs/context"}
                sources: {type: array, minItems: 2, uniqueItems: true, items: {$ref: "#/$defs/context"}}
      targets: {type: [array, "null"], minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/context"}}
      settings: {type: array, minItems: 1, uniqueItems: true, items: {enum: [aug, noaug]}}
      classifier: {enum: [mlp, svm, svm-lin, knn, dt, rf, ab, gn]}
  recognition:
    type: object
    additionalProperties: false
    required: [augment]
    properties:
      augment: {type: boolean}
  figures:
    type: object
    additionalProperties: false
    required: [illustrative_source, illustrative_target, illustrative_modality,
               illustrative_objects, features_object, features_contexts]
    properties:
      illustrative_source: {$ref: "#/$defs/context"}
      illustrative_target: {$ref: "#/$defs/context"}
      illustrative_modality: {$ref: "#/$defs/modality"}
      illustrative_objects: {type: integer, minimum: 1, maximum: 15}
      features_object: {$ref: "#/$defs/object"}
      features_contexts: {type: array, items: {$ref: "#/$defs/context"}}
  resources:
    type: object
    additionalProperties: false
    required: [threads, gpu]
    properties:
      threads: {$ref: "#/$defs/posint"}
      gpu: {type: integer, minimum: 0}
  bench:
    type: object
    additionalProperties: false
    required: [n_encoders, threads, early_exit]
    properties:
      n_encoders: {$ref: "#/$defs/posint"}
      threads: {$ref: "#/$defs/posint"}
      early_exit:
        type: object
        additionalProperties: false
        required: [source, target, repeats, epochs, threads, precisions]
        properties:
          source: {$ref: "#/$defs/context"}
          target: {$ref: "#/$defs/context"}
          repeats: {$ref: "#/$defs/posint"}
          epochs: {$ref: "#/$defs/posint"}
          threads: {type: array, minItems: 1, items: {$ref: "#/$defs/posint"}}
          precisions: {type: array, minItems: 1, uniqueItems: true, items: {enum: [fp32, bf16]}}
