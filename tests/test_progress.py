"""Stage progress lines."""

import io

from compliant.progress import Stages


def test_stages_announce_start_end_and_duration():
    stream = io.StringIO()
    stages = Stages("job", 2, stream)
    with stages.stage("first"):
        pass
    with stages.stage("second"):
        pass
    lines = stream.getvalue().splitlines()
    assert lines[0] == "job: 1/2 first…"
    assert lines[1].startswith("job: 1/2 first done in ") and "elapsed" in lines[1]
    assert lines[3].startswith("job: 2/2 second done in ")
    silent = Stages("job", 1)
    with silent.stage("quiet"):
        pass
    assert silent.done == 1
