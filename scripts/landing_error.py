#!/usr/bin/env python3
"""Landing error of elastoss model files on the throws of a dataset, in mm (numpy only).

    scripts/landing_error.py DATA.csv MODEL.json [MODEL.json ...]

Prints each model's mean, 90th percentile and maximum ground-plane error on every row of
DATA.csv, and with several models that of their mean prediction. Made for the throws between
the paper grid's points, which no model was trained or tested on:

    elastoss dataset --out midpoints.csv --levels 0.4,0.2,0,-0.2,-0.4
    scripts/landing_error.py midpoints.csv assets/model.json
"""
import json
import sys

import numpy as np

ACTIVATIONS = {
    "relu": lambda z: np.maximum(z, 0.0),
    "tanh": np.tanh,
    "sigmoid": lambda z: 1.0 / (1.0 + np.exp(-z)),
}


def predict(model, inputs):
    """The network of an elastoss-mlp/1 file (interfaces spec) on rows of 12 inputs."""
    norm_in, norm_out = model["input_normalization"], model["output_normalization"]
    z = (inputs - np.array(norm_in["shift"])) / np.array(norm_in["scale"])
    layers = model["layers"]
    for k, layer in enumerate(layers):
        z = z @ np.array(layer["weights"]).T + np.array(layer["bias"])
        if k < len(layers) - 1:
            z = ACTIVATIONS[model["activation"]](z)
    return z * np.array(norm_out["scale"]) + np.array(norm_out["shift"])


def report(name, predicted, landing):
    error_mm = 1e3 * np.hypot(*(predicted - landing).T)
    print(
        f"{name}: mean {error_mm.mean():.3f} mm, p90 {np.percentile(error_mm, 90):.3f} mm, "
        f"max {error_mm.max():.2f} mm over {len(error_mm)} throws"
    )


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    rows = np.loadtxt(sys.argv[1], delimiter=",", skiprows=1)
    inputs, landing = rows[:, :12], rows[:, 12:14]
    predictions = []
    for path in sys.argv[2:]:
        with open(path) as f:
            predicted = predict(json.load(f), inputs)[:, :2]
        predictions.append(predicted)
        report(path, predicted, landing)
    if len(predictions) > 1:
        report("mean of the models", np.mean(predictions, axis=0), landing)


if __name__ == "__main__":
    main()
