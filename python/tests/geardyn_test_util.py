"""CSV cells by column, independently of the module under test (geardyn writes no quoted
commas in these tables)."""


def csv_cells(lines):
    header = lines[0].split(",")
    rows = [l.split(",") for l in lines[1:] if l]
    return {h: [r[j] for r in rows] for j, h in enumerate(header)}
