"""apprentice.recognition's live streams: SvmHmmStream (feature frames) and
SvmHmmInputStream (raw frames through the recogniser's feature pipeline)
against the batch recogniser (a lag as long as the stream: the same labels
exactly) and against `apprentice serve`'s recogniser sessions replayed by
`apprentice stream --recognizer` (a short lag: the same labels exactly)."""

import json
import subprocess
import time

import numpy as np
import pytest

import apprentice
from apprentice.recognition import SvmHmmInputStream, SvmHmmRecognizer, SvmHmmStream
from pyext_common import CLI, action_trials, gesture_dataset, run_cli


@pytest.fixture(scope="module")
def feature_model():
    X, y = action_trials(8)
    return SvmHmmRecognizer(C=10.0, gamma=0.25).fit(X[:6], y[:6]), X[6:]


@pytest.fixture(scope="module")
def dataset_model():
    d = gesture_dataset()
    return SvmHmmRecognizer(C=10.0, gamma=0.5, features="all").fit(d), d


def collect(stream, pushes):
    """Every (frame, label) that the pushes and the final finish decide, in order."""
    frames, labels = [], []
    for push in pushes:
        f, lab = push()
        frames.append(f)
        labels.append(lab)
    f, lab = stream.finish()
    return np.concatenate(frames + [f]), np.concatenate(labels + [lab])


def test_feature_stream_with_a_long_lag_equals_predict(feature_model):
    model, X = feature_model
    for x in X:
        batch = model.predict([x])[0]
        s = SvmHmmStream(model, lag=len(x))
        f, labels = s.push(x)  # One block: nothing is decided before the end.
        assert len(f) == 0 and s.frames == len(x) and s.decided == 0
        f, labels = s.finish()
        np.testing.assert_array_equal(f, np.arange(len(x)))
        np.testing.assert_array_equal(labels, batch)
        assert s.frames == 0 and s.decided == 0  # Ready for a new sequence.
        # Frame by frame, the same.
        f, labels = collect(s, [lambda row=row: s.push(row) for row in x])
        np.testing.assert_array_equal(labels, batch)


def test_feature_stream_of_a_posterior_recogniser_decodes_by_viterbi(feature_model):
    # The same fit with decode="posterior": its stream's labels are the Viterbi
    # recogniser's batch labels.
    viterbi, X = feature_model
    Xt, yt = action_trials(8)
    posterior = SvmHmmRecognizer(C=10.0, gamma=0.25, decode="posterior").fit(Xt[:6], yt[:6])
    s = SvmHmmStream(posterior, lag=len(X[0]))
    s.push(X[0])
    np.testing.assert_array_equal(s.finish()[1], viterbi.predict([X[0]])[0])


def test_feature_stream_at_a_short_lag_decides_each_frame_lag_frames_later(feature_model):
    model, X = feature_model
    x, lag = X[0], 5
    s = SvmHmmStream(model, lag=lag)
    assert s.lag == lag
    got = []
    for k, row in enumerate(x):
        f, labels = s.push(row)
        # Frame k - lag is decided by frame k, none before frame lag.
        assert list(f) == ([k - lag] if k >= lag else []) and s.decided == max(0, k + 1 - lag)
        got.append(labels)
    f, labels = s.finish()
    np.testing.assert_array_equal(f, np.arange(len(x) - lag, len(x)))
    one_by_one = np.concatenate(got + [labels])
    # Blocks of 7 frames decide the same labels; so does the whole trial at once.
    blocks = [x[k:k + 7] for k in range(0, len(x), 7)]
    f, labels = collect(s, [lambda b=b: s.push(b) for b in blocks])
    np.testing.assert_array_equal(f, np.arange(len(x)))
    np.testing.assert_array_equal(labels, one_by_one)
    f, labels = collect(s, [lambda: s.push(x)])
    np.testing.assert_array_equal(labels, one_by_one)
    # Five frames of look-ahead: close to the batch labels, not necessarily equal.
    assert np.mean(one_by_one == model.predict([x])[0]) > 0.9


def input_columns(stream, d):
    """The columns of the dataset's primary stream that the recogniser reads, in its order."""
    names = d.streams[0][1]
    return [names.index(c) for c in stream.channels]


def test_input_stream_with_a_long_lag_equals_predict_on_the_dataset(dataset_model):
    model, d = dataset_model
    batch = model.predict(d)
    rate = d.streams[0][2]
    s = SvmHmmInputStream(model, lag=10**6, rate_hz=rate)
    assert s.rate_hz == rate and s.channels == ["x0", "x1", "x2", "x3"]
    timed = SvmHmmInputStream(model, lag=10**6)  # Timestamped frames: the same labels.
    for i in range(len(d)):
        x = d.frames(i)[:, input_columns(s, d)]
        f, labels = collect(s, [lambda: s.push(x)])
        np.testing.assert_array_equal(f, np.arange(len(x)))
        np.testing.assert_array_equal(labels, batch[i])
        f, labels = collect(timed, [lambda row=row, t=t: timed.push(row, t)
                                    for row, t in zip(x, d.times(i))])
        np.testing.assert_array_equal(labels, batch[i])


class Server:
    """`apprentice serve --models DIR --port 0` of this build, for the duration of a
    with block; `port` is the one it bound."""

    def __init__(self, models, tmp_path, *args):
        if not CLI.is_file():
            pytest.skip(f"{CLI} is not built")
        self.out = tmp_path / "serve.out"
        self.err = tmp_path / "serve.err"
        with open(self.out, "w") as out, open(self.err, "w") as err:
            self.process = subprocess.Popen([str(CLI), "serve", "--models", str(models), "--port",
                                             "0", *map(str, args)], stdout=out, stderr=err)
        self.port = None

    def __enter__(self):
        for _ in range(200):
            text = self.out.read_text()
            if "listening http=" in text:
                self.port = int(text.split("listening http=")[1].split()[0].rsplit(":", 1)[1])
                return self
            if self.process.poll() is not None:
                break
            time.sleep(0.05)
        self.__exit__()
        pytest.fail(f"serve did not start: {self.err.read_text()}")

    def __exit__(self, *exc):
        self.process.terminate()
        self.process.wait(timeout=30)


def test_input_stream_at_a_short_lag_equals_the_server_session(dataset_model, tmp_path):
    # The server runs recognition::SvmHmmInputStream per session on the frames
    # `apprentice stream --recognizer` sends (the channels its welcome names, the
    # recording's times): the Python stream at the same lag decides the same labels.
    model, d = dataset_model
    lag = 3
    d.save(str(tmp_path / "ds"))
    (tmp_path / "models").mkdir()
    model.save(str(tmp_path / "models" / "gest.json"))
    with Server(tmp_path / "models", tmp_path, "--recognizer-lag", lag) as server:
        run_cli("stream", tmp_path / "ds", "--to", f"ws://127.0.0.1:{server.port}",
                "--recognizer", "gest", "--rate", 0, "--json", tmp_path / "out.json")
    sessions = json.loads((tmp_path / "out.json").read_text())["sessions"]
    assert sorted(s["recording"] for s in sessions) == sorted(d.ids)
    s = SvmHmmInputStream(model, lag=lag)
    for session in sessions:
        i = d.ids.index(session["recording"])
        x = d.frames(i)[:, input_columns(s, d)]
        f, labels = collect(s, [lambda: s.push(x, d.times(i))])
        assert [g["frame"] for g in session["gestures"]] == list(f) == list(range(len(x)))
        assert [g["label"] for g in session["gestures"]] == list(labels), session["recording"]
        assert session["server_frames"] == len(x) and not session["errors"]


def test_streams_refuse_bad_input_with_a_clear_message(feature_model, dataset_model):
    model, X = feature_model
    s = SvmHmmStream(model, lag=2)
    with pytest.raises(apprentice.UsageError,
                       match=r"expected one frame of 4 values or a \(T, 4\) array of frames, "
                             r"found shape \(3,\)"):
        s.push(np.zeros(3))
    with pytest.raises(apprentice.UsageError, match=r"found shape \(2, 3, 4\)"):
        s.push(np.zeros((2, 3, 4)))
    s.push(X[0][:3])
    bad = X[0][3:6].copy()
    bad[1, 2] = np.nan
    with pytest.raises(apprentice.UsageError,
                       match="frame 1 of the block, value 2 is nan, expected a finite number"):
        s.push(bad)
    assert s.frames == 3 and s.decided == 1  # The refused block left the stream as it was.
    s.reset()
    with pytest.raises(apprentice.UsageError):
        s.finish()  # No frame arrived.
    with pytest.raises(apprentice.UsageError, match="lag"):
        SvmHmmStream(model, lag=-1)
    with pytest.raises(apprentice.UsageError, match="no pipeline"):
        SvmHmmInputStream(model)  # Fitted on feature frames.
    with pytest.raises(AttributeError, match="not fitted"):
        SvmHmmStream(SvmHmmRecognizer())

    model, d = dataset_model
    s = SvmHmmInputStream(model, lag=2)
    x = d.frames(0)
    with pytest.raises(apprentice.UsageError, match=r"times: expected the frames' times"):
        s.push(x[:2])  # No rate_hz: the times are needed.
    with pytest.raises(apprentice.UsageError,
                       match=r"times: expected one time per frame \(2 frames\), found shape \(3,\)"):
        s.push(x[:2], [0.0, 0.1, 0.2])
    s.push(x[:2], [0.0, 0.01])
    with pytest.raises(apprentice.UsageError,
                       match=r"times\[1\] is 0.01, expected a finite time after the previous "
                             r"frame's \(0.02"):
        s.push(x[2:4], [0.02, 0.01])
    with pytest.raises(apprentice.UsageError, match=r"times\[0\] is 0.01, .*\(0.01;"):
        s.push(x[2], 0.01)
    assert s.frames == 2
    with pytest.raises(apprentice.UsageError, match=r"expected one frame of 4 values"):
        s.push(x[:, :2], [0.02, 0.03])
