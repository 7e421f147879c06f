function t = crest_csv(file)
% CREST_CSV  One of crest's CSV files (a record, frequency data) as a struct of columns.
%   t = crest_csv("run/loop.csv") gives t.k, t.t_s, t.r_m, t.y_m, ..., each a column vector;
%   t = crest_csv("id/identification.csv") gives t.f_hz, t.abs_s_db, t.arg_s_deg, ..., t.coherence.
%   Every file crest writes has one header row of names and numbers below; -inf (a harmonic that
%   is not there) and nan are read as -Inf and NaN. The same in MATLAB and GNU Octave (importdata:
%   readtable is not in Octave). Add this folder to the path: addpath("<crest>/tools/matlab").
  d = importdata(file, ',', 1);
  if ~isstruct(d) || ~isfield(d, 'colheaders') || ~isfield(d, 'data')
    error('crest_csv:format', '%s: not a CSV with a header row of names', file);
  end
  names = d.colheaders;
  if numel(names) ~= size(d.data, 2)
    error('crest_csv:format', '%s: %d names in the header, %d columns of numbers', file, ...
          numel(names), size(d.data, 2));
  end
  t = struct();
  for i = 1:numel(names)
    t.(strtrim(names{i})) = d.data(:, i);
  end
end
