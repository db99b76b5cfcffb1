"""Stereo image pairs: the pairs table and grey-level image loading.

A pairs table is a CSV file with the columns ``pair_id,left,right`` (extra
columns are ignored). Image paths are relative to the CSV's folder unless they
are absolute. Every problem found is raised as
:class:`roadtex.errors.InputError` naming the CSV (or image) and the row or
field, so a user can fix the file without reading a traceback.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np

from roadtex.errors import InputError

#: Columns a pairs table must have.
PAIR_COLUMNS = ("pair_id", "left", "right")


class ImagePair(NamedTuple):
    """One row of a pairs table.

    Attributes
    ----------
    pair_id : str
        Identifier of the pair, unique within its table.
    left, right : pathlib.Path
        Resolved paths of the left and right images.
    """

    pair_id: str
    left: Path
    right: Path


class PairList(list):
    """List of :class:`ImagePair` that remembers the CSV it was read from.

    It behaves as a plain list of ``(pair_id, left, right)`` tuples; the extra
    attribute ``csv_path`` lets later stages name the table in their errors.
    """

    def __init__(self, pairs=(), csv_path: str | Path | None = None):
        super().__init__(pairs)
        self.csv_path = None if csv_path is None else Path(csv_path)


def read_pairs_csv(path: str | Path) -> PairList:
    """Read and validate a table of stereo image pairs.

    Parameters
    ----------
    path : str or pathlib.Path
        CSV file with a header holding at least ``pair_id``, ``left`` and
        ``right``. Relative image paths are taken from the CSV's folder;
        absolute ones are used as they are.

    Returns
    -------
    PairList
        One :class:`ImagePair` ``(pair_id, left, right)`` per data row, in
        file order, with resolved paths; ``.csv_path`` is the table itself.

    Raises
    ------
    roadtex.errors.InputError
        If the file is missing or empty, a column is missing, a row has an
        empty field, a ``pair_id`` repeats, or an image file does not exist.
        The error names the CSV and the row (by line number) and field.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "pairs table not found")
    # utf-8-sig: spreadsheet exports often start with a byte-order mark that
    # would otherwise glue itself to the first column name.
    with path.open(newline="", encoding="utf-8-sig") as fh:
        reader = csv.DictReader(fh)
        header = [name.strip() for name in (reader.fieldnames or [])]
        if not header:
            raise InputError(path, "header", f"empty file; expected columns {', '.join(PAIR_COLUMNS)}")
        missing = [c for c in PAIR_COLUMNS if c not in header]
        if missing:
            raise InputError(path, "header",
                             f"missing column(s) {', '.join(missing)}; found {', '.join(header)}; "
                             f"expected {', '.join(PAIR_COLUMNS)}")
        reader.fieldnames = header
        pairs = PairList(csv_path=path)
        first_line: dict[str, int] = {}
        for row in reader:
            line = reader.line_num
            values = {}
            for column in PAIR_COLUMNS:
                # DictReader fills a short row with None: a row missing its right image.
                value = (row.get(column) or "").strip()
                if not value:
                    raise InputError(path, f"line {line}: {column}",
                                     "empty; every pair needs a pair_id, a left and a right image")
                values[column] = value
            pair_id = values["pair_id"]
            if pair_id in first_line:
                raise InputError(path, f"line {line}: pair_id",
                                 f"duplicate pair_id {pair_id!r} (first on line {first_line[pair_id]})")
            first_line[pair_id] = line
            images = {}
            for side in ("left", "right"):
                image = Path(values[side])
                if not image.is_absolute():
                    image = path.parent / image
                if not image.is_file():
                    raise InputError(path, f"line {line} ({pair_id}): {side}", f"image {image} not found")
                images[side] = image
            pairs.append(ImagePair(pair_id, images["left"], images["right"]))
    if not pairs:
        raise InputError(path, "rows", "no image pairs listed")
    return pairs


def load_gray(path: str | Path) -> np.ndarray:
    """Load an image as 8-bit grey levels.

    Parameters
    ----------
    path : str or pathlib.Path
        Image file in any format OpenCV reads; colour is converted to grey.

    Returns
    -------
    numpy.ndarray
        2-D ``uint8`` array, shape ``(height, width)`` in pixels.

    Raises
    ------
    roadtex.errors.InputError
        If the file is missing or OpenCV cannot decode it.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "image", "file not found")
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None or image.size == 0:
        raise InputError(path, "image", "unreadable: not an image format OpenCV can decode (or a corrupt file)")
    return image


def load_pair(left: str | Path, right: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Load the left and right images of a stereo pair.

    Parameters
    ----------
    left, right : str or pathlib.Path
        Image files of the left and right cameras.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The two ``uint8`` grey-level images.

    Raises
    ------
    roadtex.errors.InputError
        If either image is missing or unreadable, or if their sizes differ
        (the message names both files and both sizes).
    """
    image_left = load_gray(left)
    image_right = load_gray(right)
    if image_left.shape != image_right.shape:
        hl, wl = image_left.shape
        hr, wr = image_right.shape
        raise InputError(left, "image size",
                         f"left image {left} is {wl}x{hl} px but right image {right} is {wr}x{hr} px; "
                         "both cameras of a pair must have the same size")
    return image_left, image_right
