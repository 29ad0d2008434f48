// vida._vida: the C++ half of the Python module `vida` (docs/python.md). Every function runs
// the code the vida command runs (cli/api.h) and raises the message the command would print:
// ValueError for bad input (exit code 2), RuntimeError for a failed run (exit code 1).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>
#include <yaml-cpp/exceptions.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>

#include "cli/api.h"
#include "config/record_io.h"
#include "store/store.h"
#include "store/variants.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace {

using vida::cli::CommandError;

// A JSON value as Python objects: dicts, lists, floats, ints, strings, None.
py::object ToPython(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<long long>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<unsigned long long>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(ToPython(e));
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = ToPython(it.value());
      return d;
    }
    default:
      return py::none();
  }
}

// Runs `f`, turning the command line's errors into Python's.
template <typename F>
auto Guard(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const CommandError& e) {
    if (e.code == vida::cli::kBadInput) throw py::value_error(e.message);
    throw std::runtime_error(e.message);
  } catch (const YAML::Exception& e) {
    std::string m = "YAML";
    if (!e.mark.is_null())
      m += " at line " + std::to_string(e.mark.line + 1) + ", column " +
           std::to_string(e.mark.column + 1);
    throw py::value_error(m + ": " + e.msg);
  }
}

vida::cli::RecordOptions RecordOptionsOf(const std::string& format,
                                         const std::optional<std::string>& units,
                                         std::optional<double> dt, int header_lines, int column,
                                         std::optional<int> time_column, int fixed_width) {
  vida::cli::RecordOptions r;
  r.format = format;
  r.units = units;
  r.dt = dt;
  if (dt && !(*dt > 0)) throw py::value_error("--record-dt: must be > 0");
  if (header_lines < 0) throw py::value_error("--header-lines: must be >= 0");
  if (column < 0 || column > vida::config::kMaxRecordColumn)
    throw py::value_error("--column: must be in 0.." +
                          std::to_string(vida::config::kMaxRecordColumn));
  if (time_column && (*time_column < 1 || *time_column > vida::config::kMaxRecordColumn))
    throw py::value_error("--time-column: must be in 1.." +
                          std::to_string(vida::config::kMaxRecordColumn));
  if (fixed_width < 0) throw py::value_error("--fixed-width: must be >= 0");
  r.header_lines = header_lines;
  r.column = column;
  r.time_column = time_column;
  r.fixed_width = fixed_width;
  return r;
}

vida::motion::Record ReadRecordOrRaise(const std::string& path,
                                       const vida::config::RecordFormat& f) {
  auto r = vida::config::ReadRecord(path, f);
  if (!r) throw py::value_error(r.error());
  return std::move(r).value();
}

py::tuple ReadRecord(const fs::path& file, const std::string& format,
                     const std::optional<std::string>& units, std::optional<double> dt,
                     int header_lines, int column, std::optional<int> time_column,
                     int fixed_width) {
  const std::string path = file.string();
  return Guard([&] {
    const auto ro =
        RecordOptionsOf(format, units, dt, header_lines, column, time_column, fixed_width);
    vida::motion::Record rec;
    {
      py::gil_scoped_release unlocked;
      rec = ReadRecordOrRaise(path, ro.Format());
    }
    py::array_t<double> a(static_cast<py::ssize_t>(rec.accel.size()));
    std::copy(rec.accel.begin(), rec.accel.end(), a.mutable_data());
    return py::make_tuple(rec.dt, a);
  });
}

py::dict RecordMetadata(const fs::path& file, const std::string& format,
                        const std::optional<std::string>& units, std::optional<double> dt,
                        int header_lines, int column, std::optional<int> time_column,
                        int fixed_width) {
  const std::string path = file.string();
  return Guard([&] {
    const auto ro =
        RecordOptionsOf(format, units, dt, header_lines, column, time_column, fixed_width);
    const vida::config::RecordFormat f = ro.Format();
    const vida::motion::Record rec = ReadRecordOrRaise(path, f);
    auto m = vida::config::RecordMetadataFor(path, f, rec);
    if (!m) throw py::value_error(m.error());
    py::dict d;
    d["name"] = rec.name;
    d["description"] = rec.description;
    d["event"] = m->event;
    d["event_date"] = m->date;
    d["event_year"] = m->year;
    d["station"] = m->station;
    d["component"] = m->component;
    d["magnitude"] = m->magnitude;
    d["metadata_source"] = m->source;
    d["dt_s"] = rec.dt;
    d["npts"] = rec.accel.size();
    d["pga_g"] = vida::motion::PgaG(rec);
    return d;
  });
}

py::object Simulate(
    const fs::path& model, const std::optional<fs::path>& record,
    const std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>>& accel,
    std::optional<double> dt, double gap, double cor, std::optional<double> sa,
    std::optional<double> scale, std::optional<double> period, const std::string& integrator,
    const std::optional<std::string>& impact_law, std::optional<double> newmark_dt,
    std::optional<double> count_speed, std::optional<double> episode_gap,
    std::optional<double> count_dt, bool no_decay, const std::optional<fs::path>& history,
    const std::string& format, const std::optional<std::string>& units,
    std::optional<double> record_dt, int header_lines, int column, std::optional<int> time_column,
    int fixed_width) {
  return Guard([&] {
    vida::cli::SimulateOptions o;
    o.model = model.string();
    o.gap = gap;
    o.cor = cor;
    o.sa = sa;
    o.scale = scale;
    o.period = period;
    o.integrator = integrator;
    if (impact_law) o.impact_law = *impact_law;
    o.dt = newmark_dt;
    o.count_speed = count_speed;
    o.episode_gap = episode_gap;
    o.count_dt = count_dt;
    o.no_decay = no_decay;
    if (history) o.history = history->string();
    o.rec =
        RecordOptionsOf(format, units, record_dt, header_lines, column, time_column, fixed_width);
    if (record.has_value() == accel.has_value())
      throw py::value_error("give exactly one of record= and accel= (with dt=)");
    if (record) {
      o.record = record->string();
    } else {
      if (!dt) throw py::value_error("accel= needs dt= (the sampling interval, s)");
      if (!(*dt > 0)) throw py::value_error("dt: must be > 0, got " + std::to_string(*dt));
      if (accel->ndim() != 1) throw py::value_error("accel: must be a 1-D array (m/s^2)");
      if (accel->size() < 2) throw py::value_error("accel: needs at least 2 samples");
      vida::motion::Record r;
      r.name = "array";
      r.description = "samples given to vida.simulate";
      r.dt = *dt;
      r.accel.assign(accel->data(), accel->data() + accel->size());
      for (double v : r.accel)
        if (!std::isfinite(v)) throw py::value_error("accel: holds a value that is not finite");
      o.samples = std::move(r);
    }
    vida::cli::SimulateOutcome out;
    {
      py::gil_scoped_release unlocked;
      out = vida::cli::Simulate(o);
    }
    return ToPython(out.json);
  });
}

py::object ModelInfo(const fs::path& model) {
  return Guard([&] { return ToPython(vida::cli::ModelInfoJson(model.string())); });
}

py::object Cell(const vida::store::Cell& c) {
  if (std::holds_alternative<long>(c)) return py::int_(std::get<long>(c));
  if (std::holds_alternative<double>(c)) return py::float_(std::get<double>(c));
  if (std::holds_alternative<std::string>(c)) return py::str(std::get<std::string>(c));
  return py::none();
}

// (columns, units, declared types, rows): the table `what` as `vida export` writes it.
py::tuple ExportTable(const fs::path& db_path, const std::string& what) {
  const std::string db = db_path.string();
  return Guard([&] {
    vida::store::ExportTable t;
    {
      py::gil_scoped_release unlocked;
      t = vida::cli::ExportTableOf(db, what);
    }
    py::list names, units, types, rows;
    for (const auto& c : t.columns) {
      names.append(c.name);
      units.append(c.unit.empty() ? py::object(py::none()) : py::object(py::str(c.unit)));
      types.append(c.type);
    }
    for (const auto& r : t.rows) {
      py::tuple row(r.size());
      for (size_t i = 0; i < r.size(); ++i) row[i] = Cell(r[i]);
      rows.append(row);
    }
    return py::make_tuple(names, units, types, rows);
  });
}

// The campaign row of a database (read-only): name, config, T1, where Sa is measured.
py::dict CampaignInfo(const fs::path& db_path) {
  const std::string db = db_path.string();
  return Guard([&] {
    if (!std::filesystem::exists(db)) throw py::value_error(db + ": no such file");
    if (vida::store::IsVariantsDatabase(db)) {
      auto vs = vida::store::VariantsStore::Open(db, /*read_only=*/true);
      if (!vs) throw py::value_error(vs.error());
      auto rows = (*vs)->Variants();
      if (!rows) throw std::runtime_error(rows.error());
      py::dict d;
      d["kind"] = "variants";
      d["name"] = std::filesystem::path(db).stem().string();
      py::list names, dbs;
      const fs::path dir = fs::path(db).parent_path();
      for (const auto& r : *rows) {
        names.append(r.name);
        dbs.append((dir / r.database).string());
      }
      d["variants"] = names;
      d["databases"] = dbs;
      return d;
    }
    auto st = vida::store::Store::OpenReadOnly(db);
    if (!st) throw py::value_error(st.error());
    auto c = (*st)->Campaign();
    if (!c) throw std::runtime_error(c.error());
    if (!*c) throw py::value_error(db + ": holds no campaign");
    py::dict d;
    d["kind"] = "campaign";
    d["name"] = (*c)->name;
    d["config_path"] = (*c)->config_path;
    d["config_hash"] = (*c)->config_hash;
    d["engine_version"] = (*c)->engine_version;
    d["t1_s"] = (*c)->t1_s;
    d["period_s"] = (*c)->period_s;
    d["schema_version"] = (*st)->schema_version();
    return d;
  });
}

}  // namespace

PYBIND11_MODULE(_vida, m) {
  m.doc() = "vida's C++ core: simulate, read records, model info, campaign tables";
  m.def("read_record", &ReadRecord, py::arg("path"), py::kw_only(), py::arg("format") = "auto",
        py::arg("units") = py::none(), py::arg("dt") = py::none(), py::arg("header_lines") = 0,
        py::arg("column") = 1, py::arg("time_column") = py::none(), py::arg("fixed_width") = 0,
        "(dt in s, numpy array of the ground acceleration in m/s^2) of a record file");
  m.def("record_metadata", &RecordMetadata, py::arg("path"), py::kw_only(),
        py::arg("format") = "auto", py::arg("units") = py::none(), py::arg("dt") = py::none(),
        py::arg("header_lines") = 0, py::arg("column") = 1, py::arg("time_column") = py::none(),
        py::arg("fixed_width") = 0,
        "what vida stores of a record: event, date, station, component, magnitude, ...");
  m.def("simulate", &Simulate, py::arg("model"), py::arg("record") = py::none(), py::kw_only(),
        py::arg("accel") = py::none(), py::arg("dt") = py::none(), py::arg("gap"), py::arg("cor"),
        py::arg("sa") = py::none(), py::arg("scale") = py::none(), py::arg("period") = py::none(),
        py::arg("integrator") = "exact", py::arg("impact_law") = py::none(),
        py::arg("newmark_dt") = py::none(), py::arg("count_speed") = py::none(),
        py::arg("episode_gap") = py::none(), py::arg("count_dt") = py::none(),
        py::arg("no_decay") = false, py::arg("history") = py::none(), py::arg("format") = "auto",
        py::arg("units") = py::none(), py::arg("record_dt") = py::none(),
        py::arg("header_lines") = 0, py::arg("column") = 1, py::arg("time_column") = py::none(),
        py::arg("fixed_width") = 0, "one simulation: the fields `vida simulate` prints");
  m.def("model_info", &ModelInfo, py::arg("model"), "what `vida model info MODEL --json` prints");
  m.def("_export_table", &ExportTable, py::arg("db"), py::arg("what"));
  m.def("_campaign_info", &CampaignInfo, py::arg("db"));
}
