"""Reads the recording a killed session left (kept by the end-to-end test
cli::recording::a_killed_session_keeps_its_recording_to_within_a_second)
with the reference MCAP reader (PyPI mcap, as Foxglove's tools read):
its messages up to within a second of the kill, read as a stream (the
file has no summary: the session never closed it); and the finished copy
`cwa recording recover` made, read through its index."""
import sys

from mcap.reader import NonSeekingReader, make_reader

kept = sys.argv[1]
killed_at_s = float(open(f"{kept}/killed_at_s").read())

ticks = []
ended = "the end of the file"
with open(f"{kept}/session.mcap", "rb") as f:
    try:
        for _, channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
            if channel.topic == "/tick":
                ticks.append(message.log_time)
    except Exception as e:  # the chunk being written when it was killed
        ended = f"{type(e).__name__}: {e}"
last_s = max(ticks) * 1e-9 if ticks else 0.0
if last_s < killed_at_s - 1.0:
    sys.exit(f"session.mcap: the reference reader read {len(ticks)} cycles, to "
             f"t = {last_s:.3f} s, of a session killed at {killed_at_s:.3f} s ({ended})")
print(f"session.mcap (killed at {killed_at_s:.3f} s): the reference reader reads "
      f"{len(ticks)} cycles, to t = {last_s:.3f} s; then {ended}")

with open(f"{kept}/recovered.mcap", "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    if summary is None or not summary.chunk_indexes:
        sys.exit("recovered.mcap: no summary or no chunk index")
    n = sum(1 for _, c, _ in reader.iter_messages() if c.topic == "/tick")
if n != len(ticks):
    sys.exit(f"recovered.mcap: {n} cycles through its index, {len(ticks)} in the recording")
print(f"recovered.mcap: {n} cycles through its index ({len(summary.chunk_indexes)} chunks)")
