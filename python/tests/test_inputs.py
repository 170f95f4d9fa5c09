"""Each input format, and clear errors for malformed inputs."""
import json

import pytest

from hierslam_tree.inputs import InputError, load_classes


def test_plain_list(tmp_path):
    p = tmp_path / "classes.txt"
    p.write_text("chair\n\n# comment\ntable\nChairs\n")
    cl = load_classes(str(p))
    assert [(c.id, c.name) for c in cl.classes] == [(0, "void"), (1, "chair"), (2, "table"),
                                                    (3, "Chairs")]
    assert cl.labels() == ["void", "chair", "table", "Chairs 2"]   # near-duplicates told apart


def test_replica_json(tmp_path):
    p = tmp_path / "info_semantic.json"
    p.write_text(json.dumps({"classes": [{"id": 3, "name": "bed"}, {"id": 1, "name": "wall"}]}))
    cl = load_classes(str(p))
    assert [(c.id, c.name) for c in cl.classes] == [(0, "void"), (3, "bed"), (1, "wall")]


def test_scannet_table(tmp_path):
    p = tmp_path / "labels.tsv"
    p.write_text("id\traw_category\tnyu40class\twnsynsetid\n"
                 "2\tchair\tchair\tn03001627\n5\tdoor\tdoor\t\n2\tstack of chairs\tchair\t\n"
                 "5\tdoors\tdoor\tn03221720\n")
    cl = load_classes(str(p))
    assert [(c.id, c.name, c.synset) for c in cl.classes] == [
        (0, "void", None), (2, "chair", "03001627"), (5, "door", "03221720")]
    assert cl.classes[1].aliases == ["stack of chairs"]


def test_real_lists(labels_dir):
    assert len(load_classes(f"{labels_dir}/replica_info_semantic_room0.json").classes) == 102
    scannet = load_classes(f"{labels_dir}/scannetv2-labels.combined.tsv")
    assert len(scannet.classes) == 550
    assert len({c.label for c in scannet.classes}) == 550
    assert len(load_classes(f"{labels_dir}/nyu40_labels.csv").classes) == 41


@pytest.mark.parametrize("name,content,message", [
    ("bad.json", "{not json", "not valid JSON"),
    ("nolist.json", '{"objects": []}', "'classes' list"),
    ("noid.tsv", "name\tcategory\nchair\tchair\n", "no id column"),
    ("badid.tsv", "id\tname\nx\tchair\n", "not an integer"),
    ("empty.txt", "\n\n# nothing\n", "empty"),
    ("void.txt", "chair\nvoid\n", "void"),
])
def test_malformed(tmp_path, name, content, message):
    p = tmp_path / name
    p.write_text(content)
    with pytest.raises(InputError) as e:
        load_classes(str(p))
    assert name in str(e.value) and message in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="missing.txt: no such file"):
        load_classes(str(tmp_path / "missing.txt"))
