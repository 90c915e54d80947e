"""schemathesis hooks for motionsmith (loaded by scripts/schemathesis.sh).

A random string is never a BVH file, so without help every generated request
that carries a clip stops at the parser with a 400 and the success paths
(their 200 bodies and schemas) go untested. These hooks let a share of the
generated requests carry real clips and real model ids instead, while the
rest of each request (options, query, other fields) stays what schemathesis
generated:

- every string field that holds BVH text (`bvh`, connect's `first` and
  `second`) and every raw text/octet-stream body may be swapped for one of a
  few clips: synthetic walks on the Bandai and CMU skeletons fetched from the
  running server, and one real Bandai Namco walk when MOTIONSMITH_WALK names
  it;
- the path parameter `id` and the body field `model_id` may be swapped for
  the id of the model the server preloaded (pinned, so DELETE cannot remove
  it: it answers the documented 422);
- the body of `POST /v1/models/import` and the inline `model` field may be
  swapped for that model's export.

Only values that were already schema-valid strings (or objects) are
replaced, with other schema-valid values, so a negative test case stays
negative.
"""

import json
import os
import urllib.request

import hypothesis.strategies as st
import schemathesis

BASE_URL = os.environ["MOTIONSMITH_URL"].rstrip("/")
# Field names whose string value is BVH text.
BVH_FIELDS = {"bvh", "first", "second"}
# Operations whose raw (non-JSON) body is BVH text.
RAW_BVH_PATHS = {"/v1/inspect", "/v1/extract-cycle", "/v1/loop", "/v1/evaluate"}


def _get(path):
    with urllib.request.urlopen(BASE_URL + path, timeout=60) as response:
        return response.read().decode("utf-8")


# Walks on the Bandai skeleton (the preloaded model's), then one on CMU's.
BANDAI_CLIPS = [
    _get("/v1/synth?frames=96&noise_deg=0.5&seed=1"),
    _get("/v1/synth?frames=96&noise_deg=0.5&seed=2&amplitude_scale=0.8"),
    _get("/v1/synth?frames=150&lead_in_frames=20&noise_deg=0.3&seed=3&amplitude_scale=1.2"),
]
if os.environ.get("MOTIONSMITH_WALK"):
    with open(os.environ["MOTIONSMITH_WALK"], encoding="utf-8") as f:
        BANDAI_CLIPS.append(f.read())
CLIPS = BANDAI_CLIPS + [_get("/v1/synth?skeleton=cmu&frames=64&seed=4")]

_models = json.loads(_get("/v1/models"))["models"]
MODEL_ID = _models[0]["model_id"] if _models else None
MODEL_EXPORT = json.loads(_get(f"/v1/models/{MODEL_ID}/export")) if MODEL_ID else None


def _slots(value, path=()):
    """Paths of the values the hooks may replace, with what may replace them."""
    if isinstance(value, dict):
        for key, item in value.items():
            here = path + (key,)
            if key in BVH_FIELDS and isinstance(item, str):
                yield here, "clip"
            elif key == "model_id" and isinstance(item, str) and MODEL_ID:
                yield here, "model_id"
            elif key == "model" and isinstance(item, dict) and MODEL_EXPORT:
                yield here, "model"
            else:
                yield from _slots(item, here)
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _slots(item, path + (index,))


def _replaced(value, path, new):
    if not path:
        return new
    head, rest = path[0], path[1:]
    if isinstance(value, dict):
        copy = dict(value)
    else:
        copy = list(value)
    copy[head] = _replaced(value[head], rest, new)
    return copy


def _choices(kind, clips):
    if kind == "clip":
        return st.sampled_from(clips)
    if kind == "model_id":
        return st.just(MODEL_ID)
    return st.just(MODEL_EXPORT)


def _substituted(body, slots):
    """The generated body; or every slot filled with real values on one
    skeleton (what reaches the success paths: analyze needs three good clips,
    blend and connect two of one skeleton); or each slot independently kept
    or replaced by any clip (mixed skeletons, half-real requests)."""
    if not slots:
        return st.just(body)

    def filled(picks):
        result = body
        for (path, _), pick in zip(slots, picks):
            if pick is not None:
                result = _replaced(result, path, pick)
        return result

    coherent = st.tuples(*[_choices(kind, BANDAI_CLIPS) for _, kind in slots])
    mixed = st.tuples(*[st.one_of(st.none(), _choices(kind, CLIPS)) for _, kind in slots])
    return st.one_of(st.just(body), coherent.map(filled), mixed.map(filled))


@schemathesis.hook
def flatmap_body(context, body):
    operation = context.operation
    path = operation.path if operation is not None else ""
    if isinstance(body, str) and path in RAW_BVH_PATHS:
        return st.one_of(st.just(body), st.sampled_from(CLIPS))
    if isinstance(body, bytes) and path in RAW_BVH_PATHS:
        return st.one_of(st.just(body), st.sampled_from([c.encode() for c in CLIPS]))
    if isinstance(body, dict) and path == "/v1/models/import" and MODEL_EXPORT:
        return st.one_of(st.just(body), st.just(MODEL_EXPORT))
    if isinstance(body, (dict, list)):
        return _substituted(body, list(_slots(body)))
    return st.just(body)


@schemathesis.hook
def flatmap_path_parameters(context, path_parameters):
    if MODEL_ID and isinstance(path_parameters, dict) and isinstance(path_parameters.get("id"), str):
        return st.one_of(st.just(path_parameters), st.just({**path_parameters, "id": MODEL_ID}))
    return st.just(path_parameters)
