"""Foxglove's own TypeScript libraries read every message of a node run, byte for byte.

@mcap/core streams the file, @foxglove/rosmsg parses the schema text and
@foxglove/rosmsg2-serialization decodes each message and encodes it again; the bytes must be
the recorded ones (nothing left over, padding zero).  Needs node and the packages of
test/foxglove/package.json (``cd test/foxglove && npm install``); skipped with the reason
where they are not installed.
"""

import json
import os
import shutil
import subprocess

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
import pytest
from test_recording import node_run

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'foxglove')
MODULES = os.environ.get('SLIDE_SIM_FOXGLOVE_MODULES', os.path.join(HERE, 'node_modules'))


def _plain_copy(source, target):
    """Copy without compression: @mcap/core's stream reader needs a zstd handler otherwise."""
    with open(source, 'rb') as src, open(target, 'wb') as out:
        reader = make_reader(src)
        header = reader.get_header()
        writer = Writer(out, compression=CompressionType.NONE)
        writer.start(header.profile, header.library)
        ids = {}
        for schema, channel, message in reader.iter_messages():
            if channel.id not in ids:
                sid = writer.register_schema(schema.name, schema.encoding, schema.data)
                ids[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, sid, dict(channel.metadata))
            writer.add_message(ids[channel.id], message.log_time, message.data,
                               message.publish_time)
        writer.finish()


@pytest.mark.skipif(shutil.which('node') is None or not os.path.isdir(
    os.path.join(MODULES, '@foxglove', 'rosmsg2-serialization')),
    reason='node or the Foxglove packages are not installed (cd test/foxglove && npm install)')
def test_foxglove_libraries_decode_every_message_to_the_same_bytes(tmp_path):
    path = tmp_path / 'run.mcap'
    node_run(path, {'sim.time_mode': 'max', 'sim.duration': 1.0})
    plain = tmp_path / 'plain.mcap'
    _plain_copy(path, plain)
    env = dict(os.environ, NODE_PATH=MODULES)
    script = os.path.join(tmp_path, 'check.mjs')
    shutil.copy(os.path.join(HERE, 'check.mjs'), script)
    os.symlink(MODULES, tmp_path / 'node_modules')
    out = subprocess.run(['node', script, str(plain)], capture_output=True, text=True,
                         timeout=120, env=env)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result['differ'] == 0, out.stdout
    assert result['counts']['/trolley/pose'] == 101 and result['counts']['/tf'] == 101
    assert result['messages'] > 900
