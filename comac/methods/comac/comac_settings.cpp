#include "comac/methods/comac/comac_settings.h"

#include "tensor/error.h"

namespace comac::methods {

namespace {
const char* predict_name(ComacPredict p) {
  switch (p) {
    case ComacPredict::Teacher: return "teacher";
    case ComacPredict::Student: return "student";
    case ComacPredict::Impa: return "impa";
    case ComacPredict::Xmpf: return "xmpf";
  }
  return "teacher";
}
}  // namespace

ComacSettings ComacSettings::from_json(const json::Value& v, const std::string& where) {
  ComacSettings s;
  if (v.is_null()) return s;
  json::ConfigReader r(v, where);
  s.resize = r.numbers("resize", s.resize);
  s.rotate = r.numbers("rotate", s.rotate);
  // "views_2d": N / "views_3d": N pick N evenly spaced views (Table 2).
  if (r.has("views_2d")) {
    const int64_t n = r.integer("views_2d");
    s.resize.clear();
    for (int64_t i = 0; i < n; ++i) s.resize.push_back(0.5 + 0.5 * static_cast<double>(i) / n);
  }
  if (r.has("views_3d")) {
    const int64_t n = r.integer("views_3d");
    s.rotate.clear();
    for (int64_t i = 1; i <= n; ++i) s.rotate.push_back(360.0 * i / (n + 1));
  }
  s.n_q = r.integer("n_q", s.n_q);
  s.n_enq = r.integer("n_enq", s.n_enq);
  s.p_rs = r.number("p_rs", s.p_rs);
  s.tau_cf = r.number("tau_cf", s.tau_cf);
  s.gamma_per_class = r.boolean("gamma_per_class", s.gamma_per_class);
  s.require_argmax = r.boolean("require_argmax", s.require_argmax);
  s.lambda_cts = r.number("lambda_cts", s.lambda_cts);
  const std::string form = r.string("contrastive_form", "printed");
  COMAC_CHECK(form == "printed" || form == "log", where, ": contrastive_form '", form, "', expected printed or log");
  s.contrastive.log_ratio = form == "log";
  s.contrastive.temperature = static_cast<float>(r.number("temperature", 1.0));
  const std::string den = r.string("contrastive_denominator", "negatives");
  COMAC_CHECK(den == "negatives" || den == "all", where, ": contrastive_denominator '", den,
              "', expected negatives or all");
  s.contrastive.denominator_all = den == "all";
  const std::string red = r.string("contrastive_reduction", "sum");
  COMAC_CHECK(red == "sum" || red == "mean", where, ": contrastive_reduction '", red, "', expected sum or mean");
  s.contrastive.mean_reduction = red == "mean";
  s.lr = r.number("lr", s.lr);
  s.params = r.string("params", s.params);
  COMAC_CHECK(s.params == "all" || s.params == "bn", where, ": params '", s.params, "', expected all or bn");
  s.lambda_s = r.number("lambda_s", s.lambda_s);
  s.clip_grad_norm = r.number("clip_grad_norm", s.clip_grad_norm);
  s.student_dropout = r.boolean("student_dropout", s.student_dropout);
  s.use_logits = r.boolean("use_logits", s.use_logits);
  s.renorm_aug_feature = r.boolean("renorm_aug_feature", s.renorm_aug_feature);
  s.renorm_centroids = r.boolean("renorm_centroids", s.renorm_centroids);
  s.renorm_source_samples = r.boolean("renorm_source_samples", s.renorm_source_samples);
  const std::string predict = r.string("predict", predict_name(s.predict));
  if (predict == "teacher")
    s.predict = ComacPredict::Teacher;
  else if (predict == "student")
    s.predict = ComacPredict::Student;
  else if (predict == "impa")
    s.predict = ComacPredict::Impa;
  else if (predict == "xmpf")
    s.predict = ComacPredict::Xmpf;
  else
    throw Error(str(where, ": predict '", predict, "', expected teacher, student, impa or xmpf"));
  s.teachers = parse_job_mode(r.string("teachers", job_mode_name(s.teachers)), where + ": teachers");
  s.raw_only = r.boolean("raw_only", false);
  s.aug_only = r.boolean("aug_only", false);
  s.no_impa = r.boolean("no_impa", false);
  s.no_xmpf = r.boolean("no_xmpf", false);
  s.no_update = r.boolean("no_update", false);
  s.no_restore = r.boolean("no_restore", false);
  r.finish();
  COMAC_CHECK(!(s.raw_only && s.aug_only), where, ": raw_only and aug_only exclude each other");
  COMAC_CHECK(s.n_q >= 1 && s.n_enq >= 0 && s.n_enq <= s.n_q, where, ": need 0 <= n_enq <= n_q and n_q >= 1");
  COMAC_CHECK(s.p_rs >= 0 && s.p_rs <= 1, where, ": p_rs ", s.p_rs, " outside [0, 1]");
  COMAC_CHECK(s.lambda_s >= 0 && s.lambda_s <= 1, where, ": lambda_s ", s.lambda_s, " outside [0, 1]");
  COMAC_CHECK(s.lr >= 0, where, ": lr ", s.lr, " is negative");
  return s;
}

json::Value ComacSettings::to_json() const {
  json::Value v = json::Value::object();
  json::Value a = json::Value::array(), b = json::Value::array();
  for (double x : resize) a.push_back(x);
  for (double x : rotate) b.push_back(x);
  v["resize"] = a;
  v["rotate"] = b;
  v["n_q"] = n_q;
  v["n_enq"] = n_enq;
  v["p_rs"] = p_rs;
  v["tau_cf"] = tau_cf;
  v["gamma_per_class"] = gamma_per_class;
  v["require_argmax"] = require_argmax;
  v["lambda_cts"] = lambda_cts;
  v["contrastive_form"] = contrastive.log_ratio ? "log" : "printed";
  v["temperature"] = static_cast<double>(contrastive.temperature);
  v["contrastive_denominator"] = contrastive.denominator_all ? "all" : "negatives";
  v["contrastive_reduction"] = contrastive.mean_reduction ? "mean" : "sum";
  v["lr"] = lr;
  v["params"] = params;
  v["lambda_s"] = lambda_s;
  v["clip_grad_norm"] = clip_grad_norm;
  v["student_dropout"] = student_dropout;
  v["use_logits"] = use_logits;
  v["renorm_aug_feature"] = renorm_aug_feature;
  v["renorm_centroids"] = renorm_centroids;
  v["renorm_source_samples"] = renorm_source_samples;
  v["predict"] = predict_name(predict);
  v["teachers"] = job_mode_name(teachers);
  v["raw_only"] = raw_only;
  v["aug_only"] = aug_only;
  v["no_impa"] = no_impa;
  v["no_xmpf"] = no_xmpf;
  v["no_update"] = no_update;
  v["no_restore"] = no_restore;
  return v;
}

}  // namespace comac::methods
