% crest's files in the MATLAB language, run by GNU Octave (README, "crest's files in Python and
% MATLAB"): the documented lines load a closed-loop record, controller.json and identification.csv,
% and reproduce what crest computed.
%   octave-cli loading_check.m CREST SOURCE_DIR RECORD_DIR WORK_DIR
% RECORD_DIR holds the linear (p = 1) Table I controller's design/controller.json and its
% closed-loop loop.csv (python_crosscheck.linear_sos writes them); WORK_DIR gets an identification.
args = argv();
[crest, source, recorded, work] = deal(args{1}, args{2}, args{3}, args{4});
addpath(fullfile(source, 'tools', 'matlab'));
if ~exist(work, 'dir'), mkdir(work); end
if exist('OCTAVE_VERSION', 'builtin')
  pkg load signal   % sosfilt; MATLAB's is in the Signal Processing Toolbox
end
failed = false;

% 1. The record and controller.json: sosfilt(sos, e) is the controller's u, sample for sample.
rec = crest_csv(fullfile(recorded, 'loop.csv'));
c = jsondecode(fileread(fullfile(recorded, 'design', 'controller.json')));
u = sosfilt(c.linear_sos.sos, rec.e_m);
worst = max(abs(u - rec.u));
scale = max(abs(rec.u));
printf('record: %d samples, %d sections: max |sosfilt(sos, e) - u| = %.3g (%.3g of max |u|)\n', ...
       numel(rec.u), size(c.linear_sos.sos, 1), worst, worst / scale);
if ~(numel(rec.u) >= 6000 && scale > 0 && worst <= 1e-9 * scale)
  printf('FAILED: sosfilt does not reproduce the record''s u\n'); failed = true;
end
if ~isequal(rec.k, (0:numel(rec.k) - 1)')
  printf('FAILED: the record''s k is not 0, 1, 2, ...\n'); failed = true;
end

% 2. identification.csv against identification.json (the same lines, written apart).
id = fullfile(work, 'id');
[status, out] = system(sprintf('"%s" identify "%s" --method multisine --points 6 --periods 3 --discard-periods 1 --f-min-hz 10 --f-max-hz 1000 --out "%s"', ...
                               crest, fullfile(source, 'deploy', 'designs', 'paper_table1.yaml'), id));
if status ~= 0
  printf('FAILED: crest identify: %s\n', out); exit(1);
end
frf = crest_csv(fullfile(id, 'identification.csv'));
j = jsondecode(fileread(fullfile(id, 'identification.json')));
p = j.points;
if iscell(p), p = [p{:}]; end
f = [p.frequency_hz]'; l_db = [p.l_db]'; l_deg = [p.l_deg]'; s_db = [p.s_db]'; coh = [p.coherence]';
dev = [max(abs(frf.f_hz - f)), max(abs(frf.abs_l_db - l_db)), max(abs(frf.arg_l_deg - l_deg)), ...
       max(abs(frf.abs_s_db - s_db)), max(abs(frf.coherence - coh))];
printf('identification: %d lines, f %g..%g Hz; CSV against JSON: max deviation of f, |L|, arg L, |S|, coherence %s\n', ...
       numel(frf.f_hz), frf.f_hz(1), frf.f_hz(end), mat2str(dev, 3));
if numel(frf.f_hz) ~= 6 || any(dev > [1e-9, 1e-7, 1e-7, 1e-7, 1e-9])
  printf('FAILED: identification.csv does not hold identification.json''s lines\n'); failed = true;
end
if ~all(isinf(frf.h3_db) & frf.h3_db < 0)  % a linear excitation of a multisine: no h3 line here
  printf('FAILED: h3_db is not -Inf (%s)\n', mat2str(frf.h3_db')); failed = true;
end
if any(diff(frf.arg_l_deg) > 180)
  printf('FAILED: arg L jumps by more than 180 deg: not unwrapped\n'); failed = true;
end

% 3. A file that is not crest's says so.
bad = fullfile(work, 'bad.csv');
fid = fopen(bad, 'w'); fprintf(fid, 'a,b\n1,2,3\n'); fclose(fid);
try
  crest_csv(bad);
  printf('FAILED: a header of 2 names over 3 columns was read\n'); failed = true;
catch e
  printf('a malformed file: %s\n', e.message);
end
exit(failed);
